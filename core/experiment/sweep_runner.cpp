#include "core/experiment/sweep_runner.h"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/base/strings.h"
#include "core/experiment/job_kind.h"
#include "core/experiment/results.h"
#include "core/experiment/slurm_executor.h"
#include "core/run/run_dir.h"

namespace nrlab {

namespace fs = std::filesystem;

namespace detail {
volatile std::sig_atomic_t g_sweep_interrupted = 0;
}  // namespace detail

namespace {

using Clock = std::chrono::steady_clock;

std::string host_name() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return host;
}

/// The last `n` non-empty lines of a log file (the reason a run failed, when it wrote no
/// summary).
std::string log_tail(const fs::path& log, size_t n) {
  std::ifstream in(log);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  if (lines.size() > n) lines.erase(lines.begin(), lines.end() - static_cast<ptrdiff_t>(n));
  return join(lines, "\n");
}

/// SIGINT / SIGTERM set the interrupt flag while a sweep runs (restored afterwards).
class InterruptGuard {
 public:
  InterruptGuard() {
    detail::g_sweep_interrupted = 0;
    struct sigaction sa {};
    sa.sa_handler = [](int) { detail::g_sweep_interrupted = 1; };
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGINT, &sa, &m_old_int);
    sigaction(SIGTERM, &sa, &m_old_term);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &m_old_int, nullptr);
    sigaction(SIGTERM, &m_old_term, nullptr);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  struct sigaction m_old_int {}, m_old_term {};
};

/// A run executing as a child process in its own process group, output into its log.
struct Child {
  pid_t pid = -1;
  Clock::time_point start;
  double time_limit = 0;  ///< seconds; 0 = none
  bool terminated = false;
  Clock::time_point terminated_at;
  std::string reason;  ///< why the executor stopped it ("timeout", "interrupted")
};

Child spawn(const std::vector<std::string>& argv, const fs::path& log) {
  fs::create_directories(log.parent_path());
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(log.string(), "cannot create the run's log file");
  Child c;
  c.start = Clock::now();
  c.pid = fork();
  if (c.pid < 0) {
    ::close(fd);
    throw Error(format("fork failed for {}", argv.front()));
  }
  if (c.pid == 0) {
    // The child: its own process group (the executor stops it and its children together),
    // output to the log, default signal handling.
    setpgid(0, 0);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    execv(args[0], args.data());
    const std::string msg = format("nrlab sweep: cannot execute {}\n", argv.front());
    (void)!::write(STDERR_FILENO, msg.data(), msg.size());
    _exit(127);
  }
  setpgid(c.pid, c.pid);  // also from the parent, so kill(-pid) works at once
  ::close(fd);
  return c;
}

/// The record of a finished child from its exit status, its summary.json and its log.
RunRecord finish(const fs::path& dir, const std::string& name, const Child& c, int status,
                 const rusage& usage, const std::string& executor) {
  RunRecord r;
  r.name = name;
  r.executor = executor;
  r.host = host_name();
  r.wall_seconds = std::chrono::duration<double>(Clock::now() - c.start).count();
  r.peak_rss_bytes = static_cast<int64_t>(usage.ru_maxrss) * 1024;
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.exit_code = -1;
    r.signal = WTERMSIG(status);
  }
  const fs::path summary_file = dir / "runs" / name / "summary.json";
  std::string summary_status, summary_error;
  if (fs::exists(summary_file)) {
    try {
      Json s = Json::parse_file(summary_file.string());
      summary_status = s.at("status").as_string();
      if (const Json* e = s.find("error")) summary_error = e->as_string();
      if (const Json* m = s.find("peak_rss_bytes")) r.peak_rss_bytes = std::max(r.peak_rss_bytes, m->as_int());
    } catch (const std::exception& e) {
      summary_error = format("unreadable summary.json: {}", e.what());
    }
  }
  if (!c.reason.empty()) {
    r.status = c.reason;
    r.error = c.reason == "timeout"
                  ? format("stopped after the time limit of {:.0f} s", c.time_limit)
                  : "stopped by an interrupt (the run restarts when the sweep is resumed)";
  } else if (r.exit_code == 0 && summary_status == "ok") {
    r.status = "ok";
  } else {
    r.status = "failed";
    r.error = !summary_error.empty() ? summary_error : log_tail(dir / "logs" / (name + ".log"), 5);
    if (r.signal) r.error = format("killed by signal {}{}", r.signal, r.error.empty() ? "" : ": " + r.error);
    if (r.error.empty()) r.error = format("exit code {}", r.exit_code);
  }
  return r;
}

void write_record(const fs::path& dir, const RunRecord& r) {
  write_file_atomic(dir / "status" / (r.name + ".json"), r.to_json().dump(2) + "\n");
}

/// Removes the folder of an unfinished run so it starts afresh.
void clear_partial(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  fs::remove_all(dir / "runs" / name, ec);
}

const Json* find_run(const Json& plan, int index) {
  if (index < 0) return plan.find("reference");
  const Json::Array& runs = plan.at("runs").as_array();
  if (index >= static_cast<int>(runs.size())) return nullptr;
  return &runs[static_cast<size_t>(index)];
}

/// Executes the runs in `indices` (plan indices, -1 = reference) with up to `jobs` children at a
/// time and `threads` threads each. Stops starting runs on an interrupt.
void execute_local(const fs::path& dir, const Json& plan, const std::vector<int>& indices,
                   int jobs, int threads, double time_limit, SweepOutcome& outcome) {
  struct Running {
    Child child;
    int index;
    std::string name;
  };
  std::vector<Running> running;
  size_t next = 0;
  const size_t total = indices.size();
  size_t finished = 0;
  while (next < total || !running.empty()) {
    // Start runs while slots are free.
    while (!detail::g_sweep_interrupted && next < total && static_cast<int>(running.size()) < jobs) {
      const int index = indices[next++];
      const Json& run = *find_run(plan, index);
      const std::string name = run.at("name").as_string();
      clear_partial(dir, name);
      Child c = spawn(detail::run_argv(plan, run, dir, threads), dir / "logs" / (name + ".log"));
      c.time_limit = time_limit;
      log_info("sweep: started {} ({} threads)", name, threads);
      running.push_back({c, index, name});
    }
    if (detail::g_sweep_interrupted) {
      for (Running& r : running)
        if (!r.child.terminated) {
          kill(-r.child.pid, SIGTERM);
          r.child.terminated = true;
          r.child.terminated_at = Clock::now();
          r.child.reason = "interrupted";
        }
      outcome.interrupted = true;
    }
    // Reap finished children; enforce time limits.
    bool reaped = false;
    for (size_t i = 0; i < running.size();) {
      Running& r = running[i];
      int status = 0;
      rusage usage{};
      pid_t p = wait4(r.child.pid, &status, WNOHANG, &usage);
      if (p == r.child.pid) {
        RunRecord rec = finish(dir, r.name, r.child, status, usage, "local");
        if (const auto old = load_run_record(dir, r.name)) rec.attempts = old->attempts + 1;
        write_record(dir, rec);
        ++finished;
        if (rec.status == "ok") {
          ++outcome.ok;
        } else if (rec.status != "interrupted") {
          ++outcome.failed;
        }
        if (rec.status == "ok")
          log_info("sweep: [{}/{}] {} ok ({:.1f} s)", finished, total, r.name, rec.wall_seconds);
        else
          log_warn("sweep: [{}/{}] {} {}: {}", finished, total, r.name, rec.status,
                   rec.error.substr(0, 300));
        running.erase(running.begin() + static_cast<ptrdiff_t>(i));
        reaped = true;
        continue;
      }
      const double age = std::chrono::duration<double>(Clock::now() - r.child.start).count();
      if (!r.child.terminated && r.child.time_limit > 0 && age > r.child.time_limit) {
        kill(-r.child.pid, SIGTERM);
        r.child.terminated = true;
        r.child.terminated_at = Clock::now();
        r.child.reason = "timeout";
      }
      if (r.child.terminated &&
          std::chrono::duration<double>(Clock::now() - r.child.terminated_at).count() > 10)
        kill(-r.child.pid, SIGKILL);
      ++i;
    }
    if (detail::g_sweep_interrupted && next < total && running.empty()) break;
    if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

std::string plan_identity(const Json& plan) {
  // What makes two plans the same sweep: the command, the base, every run's name and overrides.
  Json id = Json::object();
  id.set("command", plan.at("command"));
  id.set("base", plan.at("base"));
  if (const Json* r = plan.find("reference")) id.set("reference", r->at("overrides"));
  Json runs = Json::array();
  for (const Json& r : plan.at("runs").as_array()) {
    Json x = Json::object();
    x.set("name", r.at("name"));
    x.set("overrides", r.at("overrides"));
    runs.push_back(x);
  }
  id.set("runs", runs);
  return id.dump();
}

}  // namespace

Json RunRecord::to_json() const {
  Json j = Json::object();
  j.set("name", name);
  j.set("status", status);
  j.set("exit_code", exit_code);
  if (signal) j.set("signal", signal);
  if (!error.empty()) j.set("error", error);
  j.set("wall_seconds", wall_seconds);
  j.set("peak_rss_bytes", peak_rss_bytes);
  j.set("attempts", attempts);
  j.set("executor", executor);
  j.set("host", host);
  if (!slurm_job.empty()) j.set("slurm_job", slurm_job);
  j.set("finished_at", iso_time());
  return j;
}

RunRecord RunRecord::from_json(const Json& j) {
  RunRecord r;
  r.name = j.at("name").as_string();
  r.status = j.at("status").as_string();
  r.exit_code = static_cast<int>(j.at("exit_code").as_int());
  if (const Json* s = j.find("signal")) r.signal = static_cast<int>(s->as_int());
  if (const Json* e = j.find("error")) r.error = e->as_string();
  r.wall_seconds = j.at("wall_seconds").as_number();
  r.peak_rss_bytes = j.at("peak_rss_bytes").as_int();
  r.attempts = static_cast<int>(j.at("attempts").as_int());
  r.executor = j.at("executor").as_string();
  if (const Json* h = j.find("host")) r.host = h->as_string();
  if (const Json* s = j.find("slurm_job")) r.slurm_job = s->as_string();
  return r;
}

Json load_plan(const fs::path& sweep_dir) {
  const fs::path file = sweep_dir / "plan.json";
  if (!fs::exists(file))
    throw InputError(sweep_dir.string(), "not a sweep folder (no plan.json)");
  return Json::parse_file(file.string());
}

bool run_finished(const fs::path& sweep_dir, const std::string& name) {
  const fs::path summary = sweep_dir / "runs" / name / "summary.json";
  if (!fs::exists(summary)) return false;
  try {
    return Json::parse_file(summary.string()).at("status").as_string() == "ok";
  } catch (const std::exception&) {
    return false;
  }
}

std::optional<RunRecord> load_run_record(const fs::path& sweep_dir, const std::string& name) {
  const fs::path file = sweep_dir / "status" / (name + ".json");
  if (!fs::exists(file)) return std::nullopt;
  try {
    return RunRecord::from_json(Json::parse_file(file.string()));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

fs::path nrlab_binary(const fs::path& configured) {
  fs::path p = configured;
  if (p.empty())
    if (const char* env = std::getenv("NRLAB_BINARY"); env && *env) p = env;
  if (p.empty()) {
    std::error_code ec;
    fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec && self.filename() == "nrlab") p = self;
  }
  if (p.empty())
    throw InputError("sweep", "cannot tell which nrlab binary runs the sweep; set NRLAB_BINARY");
  p = fs::absolute(p).lexically_normal();
  if (!fs::is_regular_file(p) || access(p.c_str(), X_OK) != 0)
    throw InputError(p.string(), "the nrlab binary for the sweep's runs is missing or not executable");
  return p;
}

fs::path sweep_folder(const SweepSpec& spec, const SweepOptions& options) {
  return fs::absolute(options.out.empty() ? fs::path("runs") / "sweep" / spec.name : options.out)
      .lexically_normal();
}

std::vector<std::string> detail::run_argv(const Json& plan, const Json& run, const fs::path& dir,
                                          int threads) {
  std::vector<std::string> argv = {plan.at("nrlab").as_string(), plan.at("command").as_string(),
                                   plan.at("base").as_string()};
  for (const Json& o : run.at("overrides").as_array()) argv.push_back(o.as_string());
  argv.insert(argv.end(), {"--out", (dir / "runs" / run.at("name").as_string()).string(),
                           "--threads", std::to_string(threads)});
  // What the job kind adds to every sweep run (so that its log holds no progress bar).
  for (const std::string& o : job_kind(plan.at("command").as_string()).sweep_overrides)
    argv.push_back(o);
  return argv;
}

RunRecord run_sweep_task(const fs::path& sweep_dir, int index, int threads,
                         const std::string& executor) {
  const fs::path dir = fs::absolute(sweep_dir).lexically_normal();
  const Json plan = load_plan(dir);
  const Json* run = find_run(plan, index);
  if (!run) throw InputError((dir / "plan.json").string(), format("the plan has no run {}", index));
  const std::string name = run->at("name").as_string();
  clear_partial(dir, name);
  InterruptGuard guard;
  Child c = spawn(detail::run_argv(plan, *run, dir, threads), dir / "logs" / (name + ".log"));
  int status = 0;
  rusage usage{};
  while (true) {
    pid_t p = wait4(c.pid, &status, 0, &usage);
    if (p == c.pid) break;
    if (p < 0 && errno != EINTR) throw Error("wait4 failed for the sweep task");
    if (detail::g_sweep_interrupted && !c.terminated) {
      // Slurm cancels a task with SIGTERM: pass it on to the run.
      kill(-c.pid, SIGTERM);
      c.terminated = true;
      c.reason = "interrupted";
    }
  }
  RunRecord rec = finish(dir, name, c, status, usage, executor);
  if (const auto old = load_run_record(dir, name)) rec.attempts = old->attempts + 1;
  if (const char* job = std::getenv("SLURM_ARRAY_JOB_ID")) {
    const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
    rec.slurm_job = format("{}_{}", job, task ? task : "");
  } else if (const char* id = std::getenv("SLURM_JOB_ID")) {
    rec.slurm_job = id;
  }
  write_record(dir, rec);
  return rec;
}

void validate_sweep(const SweepSpec& spec, const SweepPlan& plan, const RunValidator& validate) {
  // Checks are quiet (a warning per run would bury the one error); they change nothing else.
  struct QuietLog {
    LogLevel level = log_level();
    QuietLog() { set_log_level(std::max(level, LogLevel::Warn)); }
    ~QuietLog() { set_log_level(level); }
  } quiet;
  std::vector<const SweepRun*> all;
  if (plan.reference) all.push_back(&*plan.reference);
  for (const SweepRun& r : plan.runs) all.push_back(&r);
  for (const SweepRun* r : all) {
    std::vector<std::string> overrides;
    for (const Assignment& a : r->overrides) overrides.push_back(a.text());
    try {
      validate(spec.command, spec.base, overrides);
    } catch (const Error& e) {
      throw ConfigError({spec.file.string()}, "",
                        format("run '{}' ({}) is invalid: {}", r->name, join(overrides, " "),
                               e.what()));
    }
  }
}

namespace {

/// The local executor: up to `jobs` child runs at a time on this machine, the reference first.
void execute_local_sweep(const ExecutionRequest& r, SweepOutcome& outcome) {
  const int cores = hardware_threads();
  // Threads per run and concurrent runs with runs x threads <= cores.
  int threads = r.spec.resources.threads;
  int jobs = r.options.jobs;
  if (threads == 0) threads = std::max(1, cores / std::max(1, jobs == 0 ? cores : jobs));
  if (jobs == 0) jobs = std::max(1, cores / threads);
  if (jobs * threads > cores) {
    const int fitted = std::max(1, cores / threads);
    log_warn("sweep: {} runs x {} threads exceed the {} cores; running {} at a time", jobs,
             threads, cores, fitted);
    jobs = fitted;
  }
  const double limit = r.spec.resources.time_minutes * 60.0;
  if (r.reference_todo) {
    SweepOutcome ref;
    execute_local(r.dir, r.plan, {-1}, 1, cores, limit, ref);
    if (ref.interrupted) outcome.interrupted = true;
    if (!ref.interrupted && !run_finished(r.dir, "reference")) {
      const auto rec = load_run_record(r.dir, "reference");
      throw InputError((r.dir / "logs" / "reference.log").string(),
                       format("the reference run failed, so no run can be compared with it: {}",
                              rec ? rec->error : "(no record)"));
    }
  }
  if (!outcome.interrupted) execute_local(r.dir, r.plan, r.todo, jobs, threads, limit, outcome);
}

}  // namespace

ExecutorRegistry& executors() {
  static ExecutorRegistry registry("executor");
  return registry;
}

void register_builtin_executors(ExecutorRegistry& r) {
  r.add("local", "child runs on this machine, up to --jobs at a time", [] {
    return Executor{[] {}, execute_local_sweep};
  });
  r.add("slurm", "one Slurm job-array task per run, followed with squeue / sacct -c", [] {
    return Executor{check_slurm_available, [](const ExecutionRequest& q, SweepOutcome& outcome) {
                      execute_slurm(q.dir, q.plan, q.spec.resources, q.reference_todo, q.todo,
                                    q.options.slurm_poll_seconds, outcome);
                    }};
  });
}

SweepOutcome run_sweep(const SweepSpec& spec, const SweepOptions& options,
                       const RunValidator& validate) {
  const fs::path dir = sweep_folder(spec, options);
  const Executor executor =
      executors().get(options.executor, {"command line"}, "--executor").factory();
  executor.check();
  const fs::path nrlab = nrlab_binary(options.nrlab);
  SweepPlan plan = plan_sweep(spec, dir);
  if (plan.runs.empty()) throw ConfigError({spec.file.string()}, "axes", "the sweep has no runs");

  // Every run's config is checked before anything runs or is written.
  validate_sweep(spec, plan, validate);

  // The folder: a new one, or the same sweep resumed.
  Json plan_json = plan_to_json(spec, plan);
  plan_json.set("nrlab", nrlab.string());
  if (fs::exists(dir / "plan.json")) {
    Json old = load_plan(dir);
    if (plan_identity(old) != plan_identity(plan_json))
      throw InputError(dir.string(),
                       "this folder holds a different sweep (other runs or overrides); resume "
                       "with the same spec, or give another --out");
  } else if (fs::exists(dir) && !fs::is_empty(dir)) {
    throw InputError(dir.string(), "the folder exists and is not a sweep folder; give another --out");
  }
  fs::create_directories(dir / "runs");
  write_file_atomic(dir / "spec.yaml", spec.yaml);
  write_file_atomic(dir / "plan.json", plan_json.dump(2) + "\n");

  SweepOutcome outcome;
  outcome.dir = dir;
  outcome.total = static_cast<int>(plan.runs.size());
  std::vector<int> todo;
  for (const SweepRun& r : plan.runs) {
    if (run_finished(dir, r.name))
      ++outcome.skipped;
    else
      todo.push_back(r.index);
  }
  const bool reference_todo = plan.reference && !run_finished(dir, "reference");
  log_info("sweep {}: {} runs ({} finished before), {} executor, folder {}", spec.name,
           outcome.total, outcome.skipped, options.executor, dir.string());

  InterruptGuard guard;
  executor.execute({dir, plan_json, spec, options, reference_todo, todo}, outcome);
  write_results(dir);
  return outcome;
}

}  // namespace nrlab
