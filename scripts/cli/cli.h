// The `nrlab` command line: one registry of subcommands, each with its own --help, and the
// argument conventions they share:
//   nrlab COMMAND [CONFIG] [a.b.c=value ...] [--out DIR] [--threads N] [--log-level LEVEL]
// Exit codes: 0 success, 2 user error (bad config, bad input), 1 internal error.
#pragma once

#include <algorithm>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/base/registry.h"

namespace nrlab::cli {

/// Arguments after the command name, split into positionals, key=value overrides and options.
struct Args {
  std::vector<std::string> positionals;
  std::vector<std::string> overrides;  ///< "a.b.c=value"
  std::filesystem::path out;           ///< --out DIR (empty: the default run folder)
  std::optional<int> threads;          ///< --threads N (0 = all cores)
  std::optional<std::string> log_level;
  bool help = false;
  std::vector<std::pair<std::string, std::string>> options;  ///< other --name value / --flag pairs

  /// Value of --name, if given. Marks it as used.
  std::optional<std::string> option(const std::string& name) const;
  bool flag(const std::string& name) const;
  /// ConfigError when an option was given that the command never asked for.
  void check_options_used() const;

 private:
  mutable std::vector<std::string> m_used;
};

/// Parses argv after the command. `value_options` are the --names that take a value (besides
/// the common ones); anything else starting with "--" is a flag. ConfigError on a malformed
/// option (missing value, non-integer thread count).
Args parse_args(const std::vector<std::string>& argv,
                const std::vector<std::string>& value_options = {});

struct Command {
  std::string summary;  ///< one line for `nrlab --help`
  std::string usage;    ///< the full --help text of the command
  std::vector<std::string> value_options;
  std::function<int(const Args&)> run;
};

using CommandRegistry = Registry<Command()>;
/// All subcommands (render, info, bench, ...).
const CommandRegistry& commands();

/// Runs `nrlab` with argv (without the program name); returns the exit code. Errors are printed
/// as one line to stderr ("nrlab: error: FILE:LINE: ...").
int run_main(const std::vector<std::string>& argv);

/// Applies --threads and --log-level (before any work).
void apply_common_options(const Args& args);

/// One "  NAME  doc" line per entry of a registry, sorted by name: help texts list the
/// registered components, never a hand-kept list.
template <class R>
std::string registry_listing(const R& registry) {
  size_t width = 0;
  for (const auto& name : registry.names()) width = std::max(width, name.size());
  std::string out;
  for (const auto& name : registry.names()) {
    const auto& e = registry.get(name);
    out += "  " + name + std::string(width + 2 - name.size(), ' ') + e.doc + "\n";
  }
  return out;
}

// Subcommand registration (one file each in scripts/cli/).
void register_render_command(CommandRegistry& r);
void register_info_command(CommandRegistry& r);
void register_bench_command(CommandRegistry& r);
void register_train_command(CommandRegistry& r);
void register_sweep_command(CommandRegistry& r);  // sweep and report
void register_dataset_command(CommandRegistry& r);
void register_colmap_command(CommandRegistry& r);

}  // namespace nrlab::cli
