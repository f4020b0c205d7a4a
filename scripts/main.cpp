// nrlab: the one command-line entry point (see scripts/cli/cli.h).
#include <string>
#include <vector>

#include "scripts/cli/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return nrlab::cli::run_main(args);
}
