#include "core/run/run_dir.h"

#include <chrono>
#include <ctime>

#include <sys/resource.h>
#include <unistd.h>

#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/base/version.h"

namespace nrlab {

namespace {
std::string timestamp() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}
}  // namespace

std::string iso_time() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

RunDir RunDir::create(const std::string& command, const std::string& name, const fs::path& out) {
  RunDir run;
  if (!out.empty()) {
    run.m_path = out;
  } else {
    fs::path base = fs::path("runs") / command / (name + "-" + timestamp());
    run.m_path = base;
    for (int i = 2; fs::exists(run.m_path); ++i)
      run.m_path = base.string() + "-" + std::to_string(i);
  }
  std::error_code ec;
  fs::create_directories(run.m_path, ec);
  if (ec) throw InputError(run.m_path.string(), "cannot create the output folder: " + ec.message());
  return run;
}

void RunDir::write_config(const Config& config) const {
  write_file_atomic(
      m_path / "config.yaml",
      "# Resolved configuration of this run: every key, including defaults.\n" + config.to_yaml());
}

void RunDir::add_output(const std::string& kind, const std::string& file) {
  m_outputs.emplace_back(kind, file);
}

Json provenance() {
  const BuildInfo& b = build_info();
  Json p = Json::object();
  p.set("nrlab_version", b.version);
  p.set("git_revision", b.git_revision);
  p.set("compiler", b.compiler);
  p.set("build_type", b.build_type);
  Json libs = Json::object();
  for (const auto& [name, version] : component_versions()) libs.set(name, version);
  p.set("libraries", libs);
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  p.set("host", std::string(host));
  p.set("hardware_threads", hardware_threads());
  return p;
}

Json make_summary(const std::string& command, const std::string& status, double wall_seconds,
                  const std::string& error) {
  Json s = Json::object();
  s.set("command", command);
  s.set("status", status);
  if (!error.empty()) s.set("error", error);
  s.set("finished_at", iso_time());
  s.set("wall_seconds", wall_seconds);
  s.set("threads", num_threads());
  // Peak resident memory of this process so far (Linux reports ru_maxrss in KiB).
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0)
    s.set("peak_rss_bytes", static_cast<int64_t>(usage.ru_maxrss) * 1024);
  Json phases = Json::object();
  for (const auto& [name, seconds] : timer_seconds())
    if (seconds > 0) phases.set(name, seconds);
  s.set("phase_seconds", phases);
  Json counters = Json::object();
  for (const auto& [name, value] : counter_values()) counters.set(name, value);
  s.set("counters", counters);
  s.set("warning_count", static_cast<int64_t>(warning_count()));
  Json warnings = Json::array();
  for (const auto& w : first_warnings()) warnings.push_back(w);
  s.set("warnings", warnings);
  s.set("provenance", provenance());
  return s;
}

void write_summary(const RunDir& run, Json& summary) {
  Json outputs = Json::object();
  for (const auto& [kind, file] : run.outputs()) outputs.set(kind, file);
  summary.set("outputs", outputs);
  write_file_atomic(run / "summary.json", summary.dump(2) + "\n");
}

}  // namespace nrlab
