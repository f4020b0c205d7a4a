// Helpers of the tests that run the nrlab command: in-process (cli::run_main with captured
// output) and as the built binary (for commands that start child processes).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "core/base/log.h"
#include "scripts/cli/cli.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {

struct CliResult {
  int code;
  std::string out, err;
};

/// Runs `nrlab ARGS... --log-level warn` in this process, capturing stdout and stderr.
inline CliResult run_cli(std::vector<std::string> args) {
  args.push_back("--log-level");
  args.push_back("warn");
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  int code = cli::run_main(args);
  CliResult r{code, ::testing::internal::GetCapturedStdout(),
              ::testing::internal::GetCapturedStderr()};
  set_log_level(LogLevel::Info);
  return r;
}

/// The nrlab binary of this build tree (what a sweep's child runs execute).
inline std::filesystem::path nrlab_exe() {
  return std::filesystem::path(NRLAB_BINARY_DIR) / "bin" / "nrlab";
}

/// Points a sweep's child runs at `binary` (NRLAB_BINARY) while alive.
struct BinaryScope {
  explicit BinaryScope(const std::filesystem::path& binary) {
    setenv("NRLAB_BINARY", binary.c_str(), 1);
  }
  ~BinaryScope() { unsetenv("NRLAB_BINARY"); }
  BinaryScope(const BinaryScope&) = delete;
  BinaryScope& operator=(const BinaryScope&) = delete;
};

/// Runs a shell command line; returns its exit code and its output (stdout and stderr).
inline std::pair<int, std::string> shell(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// A small Cornell-box spp sweep spec in `dir`: 16x16, spp 1 and 16, two seeds, a 256-spp
/// reference: 4 runs of well under a second each.
inline std::filesystem::path small_pt_sweep(const ScratchDir& dir, const std::string& name) {
  return dir.write(
      name + ".yaml",
      "name: " + name + "\ncommand: render\n"
      "base: " + (source_dir() / "configs/render/cornell_box.yaml").string() + "\n"
      "set: {film.resolution: [16, 16], render.aovs: [], output.variance: false,\n"
      "      integrator.max_depth: 4}\n"
      "reference: {set: {sampler.spp: 256, sampler.seed: 99}}\n"
      "axes: [{grid: {sampler.spp: [1, 16]}}]\n"
      "repeats: 2\nresources: {threads: 1, memory: 1G, time_minutes: 10}\n");
}

}  // namespace nrlab::testing
