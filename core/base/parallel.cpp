#include "core/base/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace nrlab {

namespace {

thread_local bool t_inside_parallel = false;

/// One loop being executed by the pool.
struct Job {
  const std::function<void(int64_t, int64_t, int)>* body = nullptr;
  int64_t n = 0;
  int64_t grain = 1;
  std::atomic<int64_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;

  void run(int thread_index) {
    while (!failed.load(std::memory_order_relaxed)) {
      int64_t begin = next.fetch_add(grain, std::memory_order_relaxed);
      if (begin >= n) break;
      int64_t end = std::min(n, begin + grain);
      try {
        (*body)(begin, end, thread_index);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        failed.store(true);
      }
    }
  }
};

class ThreadPool {
 public:
  explicit ThreadPool(int n_workers) {
    for (int i = 0; i < n_workers; ++i) m_workers.emplace_back([this, i] { worker_loop(i + 1); });
  }
  ~ThreadPool() {
    {
      std::lock_guard lock(m_mutex);
      m_stop = true;
    }
    m_wake.notify_all();
    for (auto& t : m_workers) t.join();
  }

  int size() const { return static_cast<int>(m_workers.size()) + 1; }

  void run(Job& job) {
    {
      std::lock_guard lock(m_mutex);
      m_job = &job;
      m_busy = static_cast<int>(m_workers.size());
      ++m_generation;
    }
    m_wake.notify_all();
    t_inside_parallel = true;
    job.run(0);
    t_inside_parallel = false;
    std::unique_lock lock(m_mutex);
    m_idle.wait(lock, [this] { return m_busy == 0; });
    m_job = nullptr;
  }

 private:
  void worker_loop(int thread_index) {
    t_inside_parallel = true;
    uint64_t seen = 0;
    while (true) {
      Job* job = nullptr;
      {
        std::unique_lock lock(m_mutex);
        m_wake.wait(lock, [&] { return m_stop || m_generation != seen; });
        if (m_stop) return;
        seen = m_generation;
        job = m_job;
      }
      job->run(thread_index);
      {
        std::lock_guard lock(m_mutex);
        if (--m_busy == 0) m_idle.notify_one();
      }
    }
  }

  std::vector<std::thread> m_workers;
  std::mutex m_mutex;
  std::condition_variable m_wake, m_idle;
  Job* m_job = nullptr;
  uint64_t m_generation = 0;
  int m_busy = 0;
  bool m_stop = false;
};

struct ThreadState {
  std::atomic<int> n_threads{0};
  std::mutex run_mutex;  // guards the pool and serializes top-level loops
  std::unique_ptr<ThreadPool> pool;
  std::mutex hooks_mutex;
  std::vector<std::pair<std::string, std::function<void(int)>>> hooks;
};

ThreadState& state() {
  static ThreadState s;
  return s;
}

}  // namespace

int hardware_threads() {
  return std::max(1u, std::thread::hardware_concurrency());
}

int num_threads() {
  int n = state().n_threads.load();
  return n > 0 ? n : hardware_threads();
}

void set_num_threads(int n) {
  ThreadState& s = state();
  int resolved = n > 0 ? n : hardware_threads();
  {
    // Waits for a running loop to finish; never call this from inside a loop body.
    std::lock_guard lock(s.run_mutex);
    if (s.pool && s.pool->size() != resolved) s.pool.reset();
    s.n_threads.store(resolved);
  }
  std::vector<std::pair<std::string, std::function<void(int)>>> hooks;
  {
    std::lock_guard lock(s.hooks_mutex);
    hooks = s.hooks;
  }
  for (auto& [name, hook] : hooks) hook(resolved);
}

void add_thread_count_hook(const std::string& name, std::function<void(int)> hook) {
  {
    std::lock_guard lock(state().hooks_mutex);
    state().hooks.emplace_back(name, hook);
  }
  hook(num_threads());
}

void parallel_for(int64_t n, int64_t grain,
                  const std::function<void(int64_t, int64_t, int)>& body) {
  if (n <= 0) return;
  grain = std::max<int64_t>(1, grain);
  int threads = num_threads();
  if (t_inside_parallel || threads == 1 || n <= grain) {
    for (int64_t b = 0; b < n; b += grain) body(b, std::min(n, b + grain), 0);
    return;
  }
  ThreadState& s = state();
  // Top-level loops from different user threads run one after another on the one pool.
  std::lock_guard lock(s.run_mutex);
  if (!s.pool || s.pool->size() != threads) s.pool = std::make_unique<ThreadPool>(threads - 1);
  Job job;
  job.body = &body;
  job.n = n;
  job.grain = grain;
  s.pool->run(job);
  if (job.error) std::rethrow_exception(job.error);
}

}  // namespace nrlab
