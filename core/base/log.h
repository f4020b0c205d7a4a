// Levelled logging to stderr. Thread-safe; cooperates with an active ProgressBar (the bar is
// cleared, the message printed, the bar redrawn). Warnings are counted and the first few kept,
// so every run's summary.json can list them.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/format.h"

namespace nrlab {

enum class LogLevel { Debug = 0, Info = 1, Warn = 2, Error = 3, Off = 4 };

/// Parses "debug", "info", "warn", "error", "off"; throws ConfigError on anything else.
LogLevel parse_log_level(std::string_view name);
std::string_view to_string(LogLevel level);

void set_log_level(LogLevel level);
LogLevel log_level();

/// Writes one message (a newline is appended). Prefer the log_* helpers below.
void log_message(LogLevel level, std::string_view message);

/// Number of warnings logged since start-up (or since reset_log_stats()).
size_t warning_count();
/// The first warnings logged (at most 100), in order.
std::vector<std::string> first_warnings();
void reset_log_stats();

/// Redirects output (for tests); pass an empty function to restore stderr.
void set_log_sink(std::function<void(LogLevel, std::string_view)> sink);

template <class... Args>
void log_debug(std::string_view fmt, const Args&... args) {
  if (log_level() <= LogLevel::Debug) log_message(LogLevel::Debug, format(fmt, args...));
}
template <class... Args>
void log_info(std::string_view fmt, const Args&... args) {
  if (log_level() <= LogLevel::Info) log_message(LogLevel::Info, format(fmt, args...));
}
/// Warnings are always counted, even when not printed.
template <class... Args>
void log_warn(std::string_view fmt, const Args&... args) {
  log_message(LogLevel::Warn, format(fmt, args...));
}
template <class... Args>
void log_error(std::string_view fmt, const Args&... args) {
  log_message(LogLevel::Error, format(fmt, args...));
}

}  // namespace nrlab
