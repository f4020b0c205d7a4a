// Named counters and timers (pbrt-v4's STAT_COUNTER, simplified). Hot loops keep a local count
// and add it once per tile or batch; runs report every counter in summary.json.
//   static Counter& rays = counter("embree.rays_traced");
//   rays.add(n_local);
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace nrlab {

/// A process-wide named event count. References returned by counter() stay valid forever.
class Counter {
 public:
  explicit Counter(std::string name) : m_name(std::move(name)) {}
  void add(int64_t n = 1) { m_value.fetch_add(n, std::memory_order_relaxed); }
  int64_t value() const { return m_value.load(std::memory_order_relaxed); }
  const std::string& name() const { return m_name; }
  void reset() { m_value.store(0, std::memory_order_relaxed); }

 private:
  std::string m_name;
  std::atomic<int64_t> m_value{0};
};

/// A process-wide named accumulated duration (e.g. the "render" phase).
class Timer {
 public:
  explicit Timer(std::string name) : m_name(std::move(name)) {}
  void add_seconds(double s);
  double seconds() const;
  int64_t count() const { return m_count.load(std::memory_order_relaxed); }
  const std::string& name() const { return m_name; }
  void reset();

 private:
  std::string m_name;
  std::atomic<int64_t> m_nanoseconds{0};
  std::atomic<int64_t> m_count{0};
};

/// Finds or creates the counter / timer with this name.
Counter& counter(std::string_view name);
Timer& timer(std::string_view name);

/// All counters / timers, sorted by name.
std::vector<std::pair<std::string, int64_t>> counter_values();
std::vector<std::pair<std::string, double>> timer_seconds();
/// Sets every counter and timer back to zero (between runs in one process, and in tests).
void reset_stats();

/// Wall-clock stopwatch on the steady clock.
class Stopwatch {
 public:
  Stopwatch() : m_start(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  }
  void restart() { m_start = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point m_start;
};

/// Splits a stretch of code into consecutive phases: lap(t) adds the time since construction
/// (or the previous lap) to t.
class PhaseClock {
 public:
  void lap(Timer& t) {
    t.add_seconds(m_watch.seconds());
    m_watch.restart();
  }

 private:
  Stopwatch m_watch;
};

/// Adds the lifetime of the scope to a Timer.
class ScopedTimer {
 public:
  explicit ScopedTimer(Timer& t) : m_timer(t) {}
  explicit ScopedTimer(std::string_view name) : m_timer(timer(name)) {}
  ~ScopedTimer() { m_timer.add_seconds(m_watch.seconds()); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  Timer& m_timer;
  Stopwatch m_watch;
};

}  // namespace nrlab
