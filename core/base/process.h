// Child processes for tools nrlab drives (COLMAP): one call runs a program, streams its output
// line by line to a log file and to a callback (progress), and returns its exit status.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace nrlab {

struct ProcessResult {
  int exit_code = 0;  ///< the program's exit code; 128 + N when killed by signal N
  bool started = true;  ///< false when the program could not be executed (not on PATH)
  std::string output;   ///< everything it printed (stdout and stderr interleaved), if kept
};

struct ProcessOptions {
  /// Where the output goes as it arrives (created or truncated; empty: nowhere).
  std::filesystem::path log;
  /// Called with each line of output (without the newline; a carriage return ends a line too).
  std::function<void(const std::string&)> on_line;
  /// Variables set in the child's environment (the rest is inherited).
  std::vector<std::pair<std::string, std::string>> env;
  bool keep_output = false;  ///< fill ProcessResult::output
};

/// Runs argv[0] (searched on PATH) with the arguments argv[1...], standard input from /dev/null.
/// Throws InputError naming the log when the log cannot be created.
ProcessResult run_process(const std::vector<std::string>& argv, const ProcessOptions& options = {});

/// The command line as a shell would read it back (arguments with spaces or quotes quoted).
std::string command_line(const std::vector<std::string>& argv);

}  // namespace nrlab
