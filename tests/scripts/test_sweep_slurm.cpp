// nrlab sweep through real Slurm: scripts/slurm-local.sh starts a single-node cluster on
// 127.0.0.1 (its own state folder and ports), the same small path-tracer sweep runs with the
// local and the Slurm executor and gives the same results.csv values (renders are
// deterministic); a task killed by a signal is resubmitted, a run that fails on its own is
// reported; the report of the Slurm sweep passes the browser check.
// Needs root and the Slurm packages: scripts/install-deps.sh --with-optional.
// nrlab-test-labels: slow
#include <fstream>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include "core/base/format.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "scripts/cli/cli.h"
#include "tests/scripts/cli_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;

using testing::BinaryScope;
using testing::CliResult;
using testing::nrlab_exe;
using testing::shell;

CliResult run(std::vector<std::string> args) {
  return testing::run_cli(std::move(args));
}

/// Root and the Slurm packages, or the test fails saying what is missing.
void require_slurm() {
  ASSERT_EQ(geteuid(), 0u) << "the local Slurm cluster runs as root";
  ASSERT_EQ(shell("command -v slurmctld slurmd sbatch munged").first, 0)
      << "install Slurm with scripts/install-deps.sh --with-optional";
}

/// The cluster of this test: started in the constructor, stopped (its own PIDs) at the end.
class LocalSlurm {
 public:
  // A short state folder of its own (Slurm's job sockets live there and their paths are
  // limited to 107 characters) and ports of its own, so a user's cluster is left alone.
  LocalSlurm()
      : m_state(format("/tmp/nrlab-slurm-test-{}", static_cast<int>(getpid()))),
        m_env("NRLAB_SLURM_DIR='" + m_state.string() +
              "' NRLAB_SLURM_CTLD_PORT=6917 NRLAB_SLURMD_PORT=6918 ") {
    auto [code, out] = shell(m_env + script() + " start");
    m_started = code == 0;
    m_log = out;
    const size_t at = out.rfind("export SLURM_CONF=");
    if (m_started && at != std::string::npos) {
      std::string conf = out.substr(at + 18);
      conf = conf.substr(0, conf.find('\n'));
      setenv("SLURM_CONF", conf.c_str(), 1);
    }
  }
  ~LocalSlurm() {
    shell(m_env + script() + " stop");
    unsetenv("SLURM_CONF");
    std::error_code ec;
    fs::remove_all(m_state, ec);
  }
  LocalSlurm(const LocalSlurm&) = delete;
  LocalSlurm& operator=(const LocalSlurm&) = delete;
  bool started() const { return m_started; }
  const std::string& log() const { return m_log; }

 private:
  static std::string script() { return (testing::source_dir() / "scripts/slurm-local.sh").string(); }
  fs::path m_state;
  std::string m_env, m_log;
  bool m_started = false;
};

fs::path pt_spec(const testing::ScratchDir& dir) {
  return testing::small_pt_sweep(dir, "pt_slurm");
}

std::vector<std::vector<std::string>> csv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    rows.push_back(f);
  }
  return rows;
}

/// The columns that deterministic runs must reproduce exactly: everything but times, memory
/// and the executor's bookkeeping.
std::vector<std::vector<std::string>> deterministic_columns(const fs::path& file) {
  auto rows = csv(file);
  std::vector<size_t> keep;
  for (size_t i = 0; i < rows.at(0).size(); ++i) {
    const std::string& c = rows[0][i];
    if (c == "run" || c == "status" || c == "sampler.spp" || c == "seed" || c == "spp" ||
        c.rfind("metric.", 0) == 0)
      keep.push_back(i);
  }
  std::vector<std::vector<std::string>> out;
  for (const auto& r : rows) {
    std::vector<std::string> o;
    for (size_t i : keep) o.push_back(i < r.size() ? r[i] : "");
    out.push_back(o);
  }
  return out;
}

TEST(SweepSlurm, SlurmAndLocalExecutorsGiveTheSameResults) {
  require_slurm();
  if (::testing::Test::HasFatalFailure()) return;
  testing::ScratchDir dir;
  LocalSlurm cluster;
  ASSERT_TRUE(cluster.started()) << cluster.log();
  BinaryScope bin(nrlab_exe());
  const fs::path spec = pt_spec(dir);

  CliResult local = run({"sweep", spec.string(), "--out", (dir / "local").string()});
  ASSERT_EQ(local.code, 0) << local.out << local.err;
  CliResult slurm = run({"sweep", spec.string(), "--executor", "slurm", "--poll-seconds", "0.5",
                         "--out", (dir / "slurm_sweep").string()});
  ASSERT_EQ(slurm.code, 0) << slurm.out << slurm.err;
  EXPECT_NE(slurm.out.find("4 runs: 4 ok, 0 failed"), std::string::npos) << slurm.out;

  const auto a = deterministic_columns(dir / "local/results.csv");
  const auto b = deterministic_columns(dir / "slurm_sweep/results.csv");
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(a, b) << "deterministic runs give the same values with both executors";
  EXPECT_TRUE(fs::exists(dir / "slurm_sweep/slurm/array.sbatch"));
  const std::string script = [&] {
    std::ifstream in(dir / "slurm_sweep/slurm/array.sbatch");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=1"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --mem=1G"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --time=00:10:00"), std::string::npos) << script;
  const Json rec = Json::parse_file((dir / "slurm_sweep/status/000_spp=1_seed=0.json").string());
  EXPECT_EQ(rec.at("executor").as_string(), "slurm");
  EXPECT_NE(rec.at("slurm_job").as_string().find('_'), std::string::npos) << "an array task";

  CliResult report = run({"report", (dir / "slurm_sweep").string()});
  ASSERT_EQ(report.code, 0) << report.err;
  auto [code, out] = shell((testing::source_dir() / "scripts/report/browser-check.sh").string() +
                           " '" + (dir / "slurm_sweep/report/index.html").string() + "' '" +
                           (dir / "slurm_report.png").string() + "'");
  EXPECT_EQ(code, 0) << out;
}

TEST(SweepSlurm, KilledTasksAreResubmittedAndFailedRunsReported) {
  require_slurm();
  if (::testing::Test::HasFatalFailure()) return;
  testing::ScratchDir dir;
  LocalSlurm cluster;
  ASSERT_TRUE(cluster.started()) << cluster.log();
  // Seed 1's first attempt dies of SIGKILL (as on a failing node); 16-spp runs with seed 0 fail
  // on their own, every time.
  const fs::path marker = dir / "killed_once";
  fs::path wrap = dir.write(
      "wrap.sh", "#!/bin/sh\ncase \"$*\" in\n"
                 "  *'sampler.spp=16 sampler.seed=0'*) echo 'bad run' >&2; exit 3;;\n"
                 "  *'sampler.spp=1 sampler.seed=1'*) if [ ! -e '" + marker.string() + "' ]; then touch '" +
                 marker.string() + "'; kill -9 $$; fi;;\nesac\nexec '" + nrlab_exe().string() +
                 "' \"$@\"\n");
  fs::permissions(wrap, fs::perms::owner_all);
  BinaryScope bin(wrap);
  CliResult r = run({"sweep", pt_spec(dir).string(), "--executor", "slurm", "--poll-seconds",
                     "0.5", "--out", (dir / "sweep").string()});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("4 runs: 3 ok, 1 failed"), std::string::npos) << r.out << r.err;
  const Json killed = Json::parse_file((dir / "sweep/status/001_spp=1_seed=1.json").string());
  EXPECT_EQ(killed.at("status").as_string(), "ok");
  EXPECT_EQ(killed.at("attempts").as_number(), 2) << "resubmitted once";
  const Json failed = Json::parse_file((dir / "sweep/status/002_spp=16_seed=0.json").string());
  EXPECT_EQ(failed.at("status").as_string(), "failed");
  EXPECT_EQ(failed.at("attempts").as_number(), 1) << "a run failing on its own is not retried";
  EXPECT_NE(failed.at("error").as_string().find("bad run"), std::string::npos) << failed.dump();
}

}  // namespace
}  // namespace nrlab
