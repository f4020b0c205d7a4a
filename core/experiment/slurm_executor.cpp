#include "core/experiment/slurm_executor.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/strings.h"

namespace nrlab {

namespace fs = std::filesystem;

namespace {

fs::path find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string dir; std::getline(ss, dir, ':');) {
    if (dir.empty()) continue;
    fs::path p = fs::path(dir) / program;
    if (access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

/// Single-quoted for the shell.
std::string sh_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

struct CommandResult {
  int code = -1;
  std::string out;
};

/// Runs a shell command line and captures its standard output (stderr goes to `err_file`).
CommandResult capture(const std::string& command, const fs::path& err_file) {
  CommandResult r;
  const std::string line = command + " 2>>" + sh_quote(err_file.string());
  FILE* p = popen(line.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool terminal_state(const std::string& s) {
  static const std::set<std::string> pending = {"PENDING",  "RUNNING",    "CONFIGURING",
                                                "COMPLETING", "SUSPENDED", "REQUEUED",
                                                "REQUEUE_HOLD", "REQUEUE_FED", "RESIZING",
                                                "SIGNALING", "STAGE_OUT", "STOPPED"};
  return pending.count(s) == 0;
}

/// Failures of the cluster rather than of the run: worth a resubmission.
bool transient_state(const std::string& s) {
  return s == "NODE_FAIL" || s == "PREEMPTED" || s == "BOOT_FAIL";
}

/// What squeue says about the tasks of `jobs`: array task index (or -1 for a plain job) ->
/// state, per job id; also the raw job ids of the tasks (for sacct -c).
struct QueueState {
  std::map<std::string, std::map<int, std::string>> tasks;  ///< job -> task -> state
  std::map<std::string, std::map<int, std::string>> raw;    ///< job -> task -> raw job id
  bool any_active = false;
  bool answered = true;  ///< false when squeue itself failed (the controller did not answer)
  std::map<std::string, std::string> stuck;  ///< job -> the reason it can never start
};

/// squeue reasons of pending jobs that will not start without a person: a task that slurmd
/// could not launch (held after the requeue), a dependency that failed, an admin hold.
bool stuck_reason(const std::string& r) {
  return r.find("launch failed") != std::string::npos || r == "DependencyNeverSatisfied" ||
         r == "JobHeldAdmin" || r == "BadConstraints" || r == "PartitionConfig";
}

QueueState query_queue(const std::vector<std::string>& jobs, const fs::path& err) {
  QueueState q;
  if (jobs.empty()) return q;
  CommandResult r =
      capture("squeue -h -t all -j " + join(jobs, ",") + " -o '%A|%F|%K|%T|%r'", err);
  if (r.code != 0) {
    q.answered = false;
    return q;
  }
  std::stringstream ss(r.out);
  for (std::string line; std::getline(ss, line);) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, '|');) f.push_back(x);
    if (f.size() < 4) continue;
    const std::string& raw = f[0];
    const std::string job = f[1];
    const std::string& tasks = f[2];
    const std::string& state = f[3];
    if (!terminal_state(state)) q.any_active = true;
    // Pending for a reason that never resolves by itself: the caller cancels the job.
    if (state == "PENDING" && f.size() >= 5 && stuck_reason(f[4])) q.stuck[job] = f[4];
    // %K is one index, a range list for pending tasks ("2-5,7"), or N/A for a plain job.
    if (tasks == "N/A" || tasks.empty()) {
      q.tasks[job][-1] = state;
      q.raw[job][-1] = raw;
      continue;
    }
    std::stringstream ts(tasks);
    for (std::string part; std::getline(ts, part, ',');) {
      part = part.substr(0, part.find('%'));
      size_t dash = part.find('-');
      try {
        int a = std::stoi(part.substr(0, dash));
        int b = dash == std::string::npos ? a : std::stoi(part.substr(dash + 1));
        for (int i = a; i <= b; ++i) {
          q.tasks[job][i] = state;
          if (a == b) q.raw[job][i] = raw;
        }
      } catch (const std::exception&) {
      }
    }
  }
  return q;
}

/// sacct -c (the job-completion log) for raw job ids squeue no longer lists: raw id -> state.
std::map<std::string, std::string> query_sacct(const std::vector<std::string>& raw_ids,
                                               const fs::path& err) {
  std::map<std::string, std::string> out;
  if (raw_ids.empty() || find_on_path("sacct").empty()) return out;
  CommandResult r = capture(
      "sacct -c -P -n --format=JobID,State,ExitCode -j " + join(raw_ids, ","), err);
  std::stringstream ss(r.out);
  for (std::string line; std::getline(ss, line);) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, '|');) f.push_back(x);
    if (f.size() >= 2) out[f[0]] = f[1].substr(0, f[1].find(' '));
  }
  return out;
}

struct Submitter {
  fs::path dir;
  const Json& plan;
  const SweepResources& res;
  int threads;
  fs::path err;

  /// Writes the batch script for the array (task = $SLURM_ARRAY_TASK_ID) or the reference.
  fs::path write_script(bool reference) const {
    const std::string name = plan.at("name").as_string();
    std::string s = "#!/bin/bash\n";
    s += format("#SBATCH --job-name={}\n",
                sh_quote("nrlab-" + name + (reference ? "-reference" : "")));
    s += format("#SBATCH --cpus-per-task={}\n", threads);
    s += format("#SBATCH --mem={}\n", res.memory);
    s += format("#SBATCH --time={}\n", detail::slurm_time(res.time_minutes));
    s += format("#SBATCH --output={}\n",
                (dir / "slurm" / "logs" / (reference ? "reference_%j.out" : "%A_%a.out")).string());
    if (!res.partition.empty()) s += format("#SBATCH --partition={}\n", res.partition);
    for (const std::string& a : res.sbatch_args) s += "#SBATCH " + a + "\n";
    s += "# Written by `nrlab sweep --executor slurm`: each task runs one run of plan.json.\n";
    s += "set -euo pipefail\n";
    s += format("exec {} sweep --task {} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" {}\n",
                sh_quote(plan.at("nrlab").as_string()),
                reference ? "reference" : "\"$SLURM_ARRAY_TASK_ID\"", threads,
                sh_quote(dir.string()));
    const fs::path file = dir / "slurm" / (reference ? "reference.sbatch" : "array.sbatch");
    write_file_atomic(file, s);
    fs::permissions(file, fs::perms::owner_exec, fs::perm_options::add);
    return file;
  }

  std::string submit(const fs::path& script, const std::vector<std::string>& args) const {
    std::string cmd = "sbatch --parsable";
    for (const auto& a : args) cmd += " " + sh_quote(a);
    cmd += " " + sh_quote(script.string());
    CommandResult r = capture(cmd, err);
    std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
    if (r.code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
      throw InputError(err.string(), format("sbatch failed (exit code {}): {}", r.code,
                                            read_file_or_empty(err)));
    return id;
  }

  static std::string read_file_or_empty(const fs::path& p) {
    std::error_code ec;
    if (!fs::exists(p, ec)) return "";
    std::string s = read_file(p);
    if (s.size() > 500) s = s.substr(s.size() - 500);
    return s;
  }
};

}  // namespace

std::string detail::slurm_index_list(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  std::vector<std::string> parts;
  for (size_t i = 0; i < v.size();) {
    size_t j = i;
    while (j + 1 < v.size() && v[j + 1] == v[j] + 1) ++j;
    parts.push_back(j == i ? std::to_string(v[i]) : format("{}-{}", v[i], v[j]));
    i = j + 1;
  }
  return join(parts, ",");
}

std::string detail::slurm_time(int minutes) {
  const int days = minutes / (24 * 60), hours = (minutes / 60) % 24, mins = minutes % 60;
  return days > 0 ? format("{}-{:02}:{:02}:00", days, hours, mins)
                  : format("{:02}:{:02}:00", hours, mins);
}

void check_slurm_available() {
  for (const char* p : {"sbatch", "squeue", "scancel"})
    if (find_on_path(p).empty())
      throw InputError("slurm", format("the Slurm executor needs '{}' on PATH (install the Slurm "
                                       "client, or start a local cluster with "
                                       "scripts/slurm-local.sh start)",
                                       p));
}

void execute_slurm(const fs::path& dir, const Json& plan, const SweepResources& res,
                   bool reference_todo, const std::vector<int>& todo_in, double poll_seconds,
                   SweepOutcome& outcome) {
  fs::create_directories(dir / "slurm" / "logs");
  const int threads = std::max(1, res.threads);
  Submitter sub{dir, plan, res, threads, dir / "slurm" / "sbatch.err"};
  const Json::Array& runs = plan.at("runs").as_array();
  auto name_of = [&](int index) {
    return index < 0 ? std::string("reference")
                     : runs[static_cast<size_t>(index)].at("name").as_string();
  };

  std::string reference_job;
  if (reference_todo) {
    reference_job = sub.submit(sub.write_script(true), {});
    log_info("slurm: submitted the reference run as job {}", reference_job);
  }
  std::vector<int> todo = todo_in;
  std::map<int, int> submissions;  // index -> times submitted
  std::vector<std::string> all_jobs;
  if (!reference_job.empty()) all_jobs.push_back(reference_job);
  Json jobs_log = Json::array();

  for (int round = 0; !todo.empty() || !reference_job.empty(); ++round) {
    std::string array_job;
    if (!todo.empty()) {
      std::vector<std::string> args = {
          "--array=" + detail::slurm_index_list(todo) +
          (res.max_parallel > 0 ? "%" + std::to_string(res.max_parallel) : "")};
      if (!reference_job.empty()) args.push_back("--dependency=afterok:" + reference_job);
      array_job = sub.submit(sub.write_script(false), args);
      all_jobs.push_back(array_job);
      for (int i : todo) ++submissions[i];
      log_info("slurm: submitted {} run(s) as array job {}", todo.size(), array_job);
      Json j = Json::object();
      j.set("job", array_job);
      j.set("array", detail::slurm_index_list(todo));
      jobs_log.push_back(j);
      write_file_atomic(dir / "slurm" / "jobs.json", jobs_log.dump(2) + "\n");
    }

    // Follow until no task of ours is pending or running.
    std::map<int, std::string> state;  // index -> last known Slurm state
    std::map<int, std::string> raw;    // index -> raw job id
    std::string reference_state;
    auto last_report = std::chrono::steady_clock::now();
    int unanswered = 0;
    while (true) {
      std::vector<std::string> watch;
      if (!reference_job.empty()) watch.push_back(reference_job);
      if (!array_job.empty()) watch.push_back(array_job);
      QueueState q = query_queue(watch, sub.err);
      if (!q.answered && !detail::g_sweep_interrupted) {
        // A busy or restarting controller: ask again, for a few minutes at most.
        if (++unanswered * poll_seconds > 300)
          throw InputError(sub.err.string(),
                           format("squeue has not answered for 5 minutes; job(s) {} may still "
                                  "run: wait for them (or scancel them) before running the sweep "
                                  "again, which resubmits what has not finished",
                                  join(all_jobs, ", ")));
        std::this_thread::sleep_for(std::chrono::duration<double>(poll_seconds));
        continue;
      }
      unanswered = 0;
      if (!reference_job.empty() && q.tasks[reference_job].count(-1))
        reference_state = q.tasks[reference_job][-1];
      for (const auto& [task, st] : q.tasks[array_job]) state[task] = st;
      for (const auto& [task, id] : q.raw[array_job]) raw[task] = id;
      if (detail::g_sweep_interrupted) {
        capture("scancel " + join(all_jobs, " "), sub.err);
        log_warn("slurm: interrupted; cancelled job(s) {} (the sweep resumes where it stopped)",
                 join(all_jobs, ", "));
        outcome.interrupted = true;
        return;
      }
      for (const auto& [job, reason] : q.stuck) {
        capture("scancel " + join(all_jobs, " "), sub.err);
        throw InputError((dir / "slurm").string(),
                         format("Slurm job {} cannot start ({}); cancelled the sweep's jobs. "
                                "Check the cluster (slurmd's log, `scontrol show job {}`)",
                                job, reason, job));
      }
      // A failed reference leaves the array waiting forever: cancel it and stop.
      if (!reference_job.empty() && !reference_state.empty() && terminal_state(reference_state) &&
          !run_finished(dir, "reference")) {
        if (!array_job.empty()) capture("scancel " + array_job, sub.err);
        const auto rec = load_run_record(dir, "reference");
        throw InputError((dir / "logs" / "reference.log").string(),
                         format("the reference run (job {}) ended {}: {}", reference_job,
                                reference_state, rec ? rec->error : "no record"));
      }
      if (!q.any_active) break;
      if (std::chrono::steady_clock::now() - last_report > std::chrono::seconds(30)) {
        std::map<std::string, int> counts;
        for (const auto& [task, st] : state) ++counts[st];
        std::vector<std::string> parts;
        for (const auto& [st, n] : counts) parts.push_back(format("{} {}", n, to_lower(st)));
        log_info("slurm: job {}: {}", array_job.empty() ? reference_job : array_job,
                 join(parts, ", "));
        last_report = std::chrono::steady_clock::now();
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(poll_seconds));
    }
    reference_job.clear();

    // Tasks squeue no longer knows: ask the job-completion log.
    std::vector<std::string> unknown_raw;
    for (int i : todo)
      if (!state.count(i) || !terminal_state(state[i]))
        if (raw.count(i)) unknown_raw.push_back(raw[i]);
    const auto sacct = query_sacct(unknown_raw, sub.err);
    for (int i : todo)
      if (raw.count(i) && sacct.count(raw[i])) state[i] = sacct.at(raw[i]);

    // Gather: the run folders and the tasks' records are the results; Slurm's state explains
    // the runs that left none.
    std::vector<int> retry;
    for (int i : todo) {
      const std::string name = name_of(i);
      if (run_finished(dir, name)) {
        ++outcome.ok;
        continue;
      }
      const std::string st = state.count(i) ? state[i] : "UNKNOWN";
      std::optional<RunRecord> rec = load_run_record(dir, name);
      const bool task_recorded = rec && rec->executor == "slurm" && !rec->slurm_job.empty() &&
                                 rec->slurm_job.rfind(array_job + "_", 0) == 0;
      if (!task_recorded) {
        // Killed by Slurm before it could record anything (time limit, memory, cancel).
        RunRecord r;
        r.name = name;
        r.executor = "slurm";
        r.status = st == "TIMEOUT" ? "timeout" : "failed";
        r.exit_code = -1;
        r.error = format("Slurm task {}_{} ended {} without a result (see {})", array_job, i, st,
                         (dir / "slurm" / "logs" / format("{}_{}.out", array_job, i)).string());
        r.attempts = rec ? rec->attempts + 1 : 1;
        r.slurm_job = format("{}_{}", array_job, i);
        write_file_atomic(dir / "status" / (name + ".json"), r.to_json().dump(2) + "\n");
        rec = r;
      }
      // Resubmit what failed for the cluster's reasons (or vanished without a record); a run
      // that failed on its own (bad input, divergence) would fail again.
      const bool hit_limit = st == "TIMEOUT" || st == "OUT_OF_MEMORY" || st == "CANCELLED" ||
                             st == "DEADLINE";
      const bool transient =
          !hit_limit && (transient_state(st) || !task_recorded || rec->signal != 0);
      if (transient && submissions[i] <= res.retries) {
        retry.push_back(i);
        log_warn("slurm: {} ended {} ({}); resubmitting", name, st, rec->error.substr(0, 200));
      } else {
        ++outcome.failed;
        log_warn("slurm: {} {}: {}", name, rec->status, rec->error.substr(0, 300));
      }
    }
    todo = retry;
  }
}

}  // namespace nrlab
