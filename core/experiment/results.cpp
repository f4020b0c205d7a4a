#include "core/experiment/results.h"

#include <algorithm>
#include <cmath>

#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/strings.h"
#include "core/config/config.h"
#include "core/experiment/job_kind.h"
#include "core/experiment/sweep_runner.h"

namespace nrlab {

namespace fs = std::filesystem;

namespace {

Json read_summary(const fs::path& file) {
  if (!fs::exists(file)) return Json();
  try {
    return Json::parse_file(file.string());
  } catch (const std::exception&) {
    return Json();
  }
}

/// Integers as integers; other numbers as the shortest text that reads back exactly.
std::string number_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15)
    return std::to_string(static_cast<int64_t>(v));
  return detail::float_text(v);
}

std::string csv_field(const Json& v) {
  std::string s;
  if (v.is_null()) return "";
  if (v.is_string())
    s = v.as_string();
  else if (v.is_number())
    s = number_text(v.as_number());
  else
    s = v.dump();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::vector<Json> collect_results(const fs::path& sweep_dir) {
  const Json plan = load_plan(sweep_dir);
  const JobKind kind = job_kind(plan.at("command").as_string());
  std::vector<Json> rows;
  for (const Json& run : plan.at("runs").as_array()) {
    const std::string name = run.at("name").as_string();
    Json row = Json::object();
    row.set("run", name);
    row.set("index", run.at("index"));
    row.set("repeat", run.at("repeat"));
    if (const Json* seed = run.find("seed")) row.set("seed", *seed);
    for (const auto& [key, value] : run.at("values").as_object()) row.set(key, value);

    const std::optional<RunRecord> rec = load_run_record(sweep_dir, name);
    const Json summary = read_summary(sweep_dir / "runs" / name / "summary.json");
    std::string status = rec ? rec->status : "pending";
    if (summary.is_object() && summary.at("status").as_string() == "ok") status = "ok";
    row.set("status", status);
    if (summary.is_object()) {
      if (const Json* m = summary.find("metrics"))
        for (const auto& [k, v] : m->as_object())
          if (v.is_number() && k != "relmse_eps") row.set("metric." + k, v);
      // The job kind's time and summary fields; what a failed run did not write stays empty.
      if (const Json* t = find_summary_value(summary, kind.time_key); t && t->is_number())
        row.set("time_seconds", *t);
      for (const SummaryField& f : kind.summary_fields)
        if (Json v = summary_field_value(summary, f); !v.is_null()) row.set(f.column, v);
      row.set("wall_seconds", summary.at("wall_seconds"));
    } else if (rec) {
      row.set("wall_seconds", rec->wall_seconds);
    }
    int64_t peak = 0;
    if (summary.is_object())
      if (const Json* p = summary.find("peak_rss_bytes")) peak = p->as_int();
    if (rec) peak = std::max(peak, rec->peak_rss_bytes);
    if (peak > 0) row.set("peak_memory_mib", static_cast<double>(peak) / (1024.0 * 1024.0));
    if (rec) {
      row.set("attempts", rec->attempts);
      row.set("executor", rec->executor);
      if (status != "ok" && !rec->error.empty()) row.set("error", rec->error);
    }
    rows.push_back(row);
  }
  return rows;
}

std::vector<std::string> result_columns(const std::vector<Json>& rows,
                                        const std::vector<std::string>& axis_keys,
                                        const JobKind& kind) {
  std::vector<std::string> cols = {"run", "status"};
  cols.insert(cols.end(), axis_keys.begin(), axis_keys.end());
  auto add = [&](const std::string& c) {
    if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
  };
  bool any_seed = false;
  for (const Json& r : rows) any_seed = any_seed || r.find("seed");
  if (any_seed) add("seed");
  for (const Json& r : rows)
    for (const auto& [k, v] : r.as_object())
      if (k.rfind("metric.", 0) == 0) add(k);
  std::vector<std::string> rest = {"time_seconds", "wall_seconds", "peak_memory_mib"};
  for (const SummaryField& f : kind.summary_fields) rest.push_back(f.column);
  rest.insert(rest.end(), {"attempts", "executor", "error"});
  for (const std::string& c : rest)
    for (const Json& r : rows)
      if (r.find(c)) {
        add(c);
        break;
      }
  return cols;
}

std::vector<Json> write_results(const fs::path& sweep_dir) {
  const Json plan = load_plan(sweep_dir);
  std::vector<std::string> axis_keys;
  for (const Json& k : plan.at("axis_keys").as_array()) axis_keys.push_back(k.as_string());
  std::vector<Json> rows = collect_results(sweep_dir);
  const std::vector<std::string> cols =
      result_columns(rows, axis_keys, job_kind(plan.at("command").as_string()));
  std::string csv = join(cols, ",") + "\n";
  std::string jsonl;
  for (const Json& r : rows) {
    std::vector<std::string> fields;
    for (const std::string& c : cols) {
      const Json* v = r.find(c);
      fields.push_back(v ? csv_field(*v) : "");
    }
    csv += join(fields, ",") + "\n";
    jsonl += r.dump() + "\n";
  }
  write_file_atomic(sweep_dir / "results.csv", csv);
  write_file_atomic(sweep_dir / "results.jsonl", jsonl);
  return rows;
}

}  // namespace nrlab
