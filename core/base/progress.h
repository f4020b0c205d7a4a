// A progress bar for long loops. On a terminal it redraws one line (percentage, bar, rate, ETA)
// at most ten times a second; otherwise (a log file, CI) it prints one line at every 10%.
// update() is thread-safe and cheap enough to call once per tile or batch.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

namespace nrlab {

class ProgressBar;
namespace detail {
/// Runs `write` (which prints whole lines to stderr) with the terminal locked: an active
/// terminal bar is cleared first and redrawn afterwards. The logger uses it for every message.
void write_terminal(const std::function<void()>& write);
}  // namespace detail

class ProgressBar {
 public:
  enum class Mode { Auto, Terminal, Lines, Silent };

  /// `total` units of work named `unit` ("px", "rays", "steps"). Mode::Auto picks Terminal when
  /// stderr is a terminal and Lines otherwise; the log level "warn" or above silences it.
  ProgressBar(std::string label, int64_t total, std::string unit = "it", Mode mode = Mode::Auto);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Adds `n` completed units.
  void update(int64_t n = 1);
  /// Extra text shown after the rate (e.g. "loss 0.0123"). Thread-safe.
  void set_postfix(const std::string& text);
  /// Marks the work finished and prints the final line (idempotent).
  void done();

  int64_t completed() const { return m_done.load(std::memory_order_relaxed); }
  /// The line the bar would print now (used by the terminal redraw and by tests).
  std::string status_line() const;

 private:
  friend void detail::write_terminal(const std::function<void()>&);
  void draw_terminal();

  std::string m_label;
  std::string m_unit;
  int64_t m_total;
  Mode m_mode;
  std::atomic<int64_t> m_done{0};
  std::atomic<int> m_last_decile{0};
  std::atomic<int64_t> m_last_draw_ns{0};
  std::chrono::steady_clock::time_point m_start;
  mutable std::mutex m_mutex;
  std::string m_postfix;
  bool m_finished = false;
};

/// "1.23 M", "456 k", "12.0": three significant digits with an SI prefix.
std::string human_number(double value);
/// "3.2 s", "4 min 05 s", "1 h 02 min".
std::string human_duration(double seconds);

}  // namespace nrlab
