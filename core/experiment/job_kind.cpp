#include "core/experiment/job_kind.h"

#include "core/base/check.h"

namespace nrlab {

JobKindRegistry& job_kinds() {
  static JobKindRegistry registry("job kind");
  return registry;
}

JobKind job_kind(std::string_view name, const SourceLocation& where, const std::string& key) {
  JobKind kind = job_kinds().get(name, where, key).factory();
  NR_CHECK_MSG(kind.name == name, "job kind '{}' describes itself as '{}'", name, kind.name);
  NR_CHECK_MSG(static_cast<bool>(kind.check), "job kind '{}' has no check", name);
  return kind;
}

const Json* find_summary_value(const Json& summary, std::string_view path) {
  const Json* node = &summary;
  while (node) {
    const size_t dot = path.find('.');
    node = node->find(path.substr(0, dot));
    if (dot == std::string_view::npos) return node;
    path.remove_prefix(dot + 1);
  }
  return nullptr;
}

Json summary_field_value(const Json& summary, const SummaryField& field) {
  const Json* v = find_summary_value(summary, field.path);
  if (!v || !v->is_number()) return Json();
  return field.scale == 1 ? *v : Json(v->as_number() * field.scale);
}

}  // namespace nrlab
