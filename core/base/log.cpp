#include "core/base/log.h"

#include <chrono>
#include <cstdio>
#include <mutex>

#include "core/base/error.h"
#include "core/base/progress.h"

namespace nrlab {

namespace {

struct LogState {
  std::mutex mutex;
  LogLevel level = LogLevel::Info;
  size_t n_warnings = 0;
  std::vector<std::string> warnings;
  std::function<void(LogLevel, std::string_view)> sink;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

LogState& state() {
  static LogState s;
  return s;
}

constexpr size_t kMaxKeptWarnings = 100;

}  // namespace

LogLevel parse_log_level(std::string_view name) {
  if (name == "debug") return LogLevel::Debug;
  if (name == "info") return LogLevel::Info;
  if (name == "warn") return LogLevel::Warn;
  if (name == "error") return LogLevel::Error;
  if (name == "off") return LogLevel::Off;
  throw ConfigError(
      {}, "log_level",
      format("unknown log level '{}' (expected debug, info, warn, error or off)", name));
}

std::string_view to_string(LogLevel level) {
  switch (level) {
    case LogLevel::Debug:
      return "debug";
    case LogLevel::Info:
      return "info";
    case LogLevel::Warn:
      return "warn";
    case LogLevel::Error:
      return "error";
    case LogLevel::Off:
      return "off";
  }
  return "?";
}

void set_log_level(LogLevel level) {
  state().level = level;
}
LogLevel log_level() {
  return state().level;
}

void log_message(LogLevel level, std::string_view message) {
  LogState& s = state();
  std::lock_guard lock(s.mutex);
  if (level == LogLevel::Warn) {
    ++s.n_warnings;
    if (s.warnings.size() < kMaxKeptWarnings) s.warnings.emplace_back(message);
  }
  if (level < s.level) return;
  if (s.sink) {
    s.sink(level, message);
    return;
  }
  double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.start).count();
  detail::write_terminal([&] {
    std::fprintf(stderr, "[%8.3fs] %s: %.*s\n", t, std::string(to_string(level)).c_str(),
                 static_cast<int>(message.size()), message.data());
  });
}

size_t warning_count() {
  std::lock_guard lock(state().mutex);
  return state().n_warnings;
}

std::vector<std::string> first_warnings() {
  std::lock_guard lock(state().mutex);
  return state().warnings;
}

void reset_log_stats() {
  std::lock_guard lock(state().mutex);
  state().n_warnings = 0;
  state().warnings.clear();
}

void set_log_sink(std::function<void(LogLevel, std::string_view)> sink) {
  std::lock_guard lock(state().mutex);
  state().sink = std::move(sink);
}

}  // namespace nrlab
