#include "scripts/cli/cli.h"

#include <charconv>
#include <cstdio>
#include <iostream>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/strings.h"
#include "core/base/version.h"
#include "core/run/run_dir.h"
#include "neural/runtime.h"
#include "scripts/cli/register_all.h"

namespace nrlab::cli {

std::optional<std::string> Args::option(const std::string& name) const {
  m_used.push_back(name);
  for (const auto& [n, v] : options)
    if (n == name) return v;
  return std::nullopt;
}

bool Args::flag(const std::string& name) const {
  return option(name).has_value();
}

void Args::check_options_used() const {
  for (const auto& [n, v] : options)
    if (std::find(m_used.begin(), m_used.end(), n) == m_used.end())
      throw ConfigError({"command line"}, "",
                        format("unknown option '--{}'{}", n, did_you_mean(n, m_used)));
}

namespace {

/// "a.b.c=value" is an override; a path that contains '=' (a sweep's run folder
/// "runs/003_spp=16") is not: keys have no '/', and an existing file or folder is a path.
bool is_override(const std::string& s) {
  const size_t eq = s.find('=');
  if (eq == std::string::npos || eq == 0 || s[0] == '-') return false;
  if (s.substr(0, eq).find('/') != std::string::npos) return false;
  std::error_code ec;
  return !std::filesystem::exists(s, ec);
}

}  // namespace

Args parse_args(const std::vector<std::string>& argv,
                const std::vector<std::string>& value_options) {
  Args a;
  const SourceLocation where{"command line"};
  auto takes_value = [&](const std::string& n) {
    return n == "out" || n == "threads" || n == "log-level" ||
           std::find(value_options.begin(), value_options.end(), n) != value_options.end();
  };
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s == "-h" || s == "--help") {
      a.help = true;
    } else if (s.rfind("--", 0) == 0 && s.size() > 2) {
      std::string name = s.substr(2), value;
      size_t eq = name.find('=');
      bool has_inline = eq != std::string::npos;
      if (has_inline) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
      if (takes_value(name)) {
        if (!has_inline) {
          if (i + 1 >= argv.size())
            throw ConfigError(where, "", format("option --{} needs a value", name));
          value = argv[++i];
        }
      } else if (has_inline) {
        throw ConfigError(where, "", format("option --{} does not take a value", name));
      }
      if (name == "out") {
        a.out = value;
      } else if (name == "threads") {
        int n = -1;
        auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
        if (ec != std::errc() || ptr != value.data() + value.size() || n < 0)
          throw ConfigError(where, "",
                            format("--threads expects a non-negative integer, got '{}'", value));
        a.threads = n;
      } else if (name == "log-level") {
        a.log_level = value;
      } else {
        a.options.emplace_back(name, value);
      }
    } else if (is_override(s)) {
      a.overrides.push_back(s);
    } else {
      a.positionals.push_back(s);
    }
  }
  return a;
}

void apply_common_options(const Args& args) {
  if (args.log_level) set_log_level(parse_log_level(*args.log_level));
  if (args.threads) set_num_threads(*args.threads);
}

const CommandRegistry& commands() {
  static const CommandRegistry registry = [] {
    CommandRegistry r("command");
    register_render_command(r);
    register_info_command(r);
    register_bench_command(r);
    register_train_command(r);
    register_sweep_command(r);
    register_dataset_command(r);
    register_colmap_command(r);
    return r;
  }();
  return registry;
}

namespace {

void print_main_help() {
  std::printf(
      "nrlab: neural rendering and global illumination on the CPU.\n\n"
      "Usage: nrlab COMMAND [ARGS...]    (nrlab COMMAND --help for details)\n\nCommands:\n");
  for (const auto& e : commands().entries()) {
    Command c = e.factory();
    std::printf("  %-10s %s\n", e.name.c_str(), c.summary.c_str());
  }
  std::printf(
      "\nCommon options: --out DIR, --threads N (0 = all cores), --log-level "
      "debug|info|warn|error.\n"
      "Configs take key=value overrides, e.g. sampler.spp=64 film.resolution=[128,128].\n"
      "Exit codes: 0 success, 2 bad config or input, 1 internal error.\n");
}

}  // namespace

int run_main(const std::vector<std::string>& argv) {
  try {
    // LibTorch's version and thread pools join the one thread setting before any command runs;
    // every library's components join the registries.
    neural::init_runtime();
    register_all();
    if (argv.empty() || argv[0] == "-h" || argv[0] == "--help" || argv[0] == "help") {
      if (argv.size() >= 2) {
        Command c = commands().get(argv[1]).factory();
        std::printf("%s", c.usage.c_str());
        return 0;
      }
      print_main_help();
      return argv.empty() ? 2 : 0;
    }
    if (argv[0] == "--version") {
      std::printf("%s\n", provenance().dump(2).c_str());
      return 0;
    }
    const auto* entry = commands().find(argv[0]);
    if (!entry)
      throw ConfigError(
          {"command line"}, "",
          format("unknown command '{}'{}; commands: {}", argv[0],
                 did_you_mean(argv[0], commands().names()), join(commands().names(), ", ")));
    Command cmd = entry->factory();
    Args args =
        parse_args(std::vector<std::string>(argv.begin() + 1, argv.end()), cmd.value_options);
    if (args.help) {
      std::printf("%s", cmd.usage.c_str());
      return 0;
    }
    apply_common_options(args);
    return cmd.run(args);
  } catch (const std::exception& e) {
    int code = exit_code_for(e);
    std::fprintf(stderr, "nrlab: %s: %s\n", code == 2 ? "error" : "internal error", e.what());
    return code;
  }
}

}  // namespace nrlab::cli
