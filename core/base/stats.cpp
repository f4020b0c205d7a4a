#include "core/base/stats.h"

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>

namespace nrlab {

namespace {

struct StatsRegistry {
  std::mutex mutex;
  std::map<std::string, std::unique_ptr<Counter>, std::less<>> counters;
  std::map<std::string, std::unique_ptr<Timer>, std::less<>> timers;
};

StatsRegistry& registry() {
  // Never destroyed: counters are referenced from function-local statics and thread-exit
  // paths that may run after static destruction (see stats.h: references stay valid).
  static StatsRegistry* r = new StatsRegistry;
  return *r;
}

template <class T, class Map>
T& find_or_create(Map& map, std::string_view name) {
  auto it = map.find(name);
  if (it == map.end())
    it = map.emplace(std::string(name), std::make_unique<T>(std::string(name))).first;
  return *it->second;
}

}  // namespace

void Timer::add_seconds(double s) {
  m_nanoseconds.fetch_add(static_cast<int64_t>(s * 1e9), std::memory_order_relaxed);
  m_count.fetch_add(1, std::memory_order_relaxed);
}

double Timer::seconds() const {
  return static_cast<double>(m_nanoseconds.load()) * 1e-9;
}

void Timer::reset() {
  m_nanoseconds.store(0);
  m_count.store(0);
}

Counter& counter(std::string_view name) {
  std::lock_guard lock(registry().mutex);
  return find_or_create<Counter>(registry().counters, name);
}

Timer& timer(std::string_view name) {
  std::lock_guard lock(registry().mutex);
  return find_or_create<Timer>(registry().timers, name);
}

std::vector<std::pair<std::string, int64_t>> counter_values() {
  std::lock_guard lock(registry().mutex);
  std::vector<std::pair<std::string, int64_t>> out;
  for (const auto& [name, c] : registry().counters) out.emplace_back(name, c->value());
  return out;
}

std::vector<std::pair<std::string, double>> timer_seconds() {
  std::lock_guard lock(registry().mutex);
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [name, t] : registry().timers) out.emplace_back(name, t->seconds());
  return out;
}

void reset_stats() {
  std::lock_guard lock(registry().mutex);
  for (auto& [name, c] : registry().counters) c->reset();
  for (auto& [name, t] : registry().timers) t->reset();
}

}  // namespace nrlab
