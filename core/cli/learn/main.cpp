// imos-learn: the learning commands of the CLI, the only executable that links libtorch.
// `imos train ...` replaces itself by `imos-learn train ...` (cli/exec_sibling.cpp), so that
// the other commands start without libtorch. Exit status and errors as `imos` (cli/main.cpp).
#include <algorithm>

#include "cli/args.h"
#include "cli/commands.h"

int main(int argc, char** argv) {
  const std::string command = argc > 1 ? argv[1] : "";
  const imos::cli::Argv rest(argv + std::min(argc, 2), argv + argc);
  return imos::cli::run_reporting_errors([&]() -> int {
    if (command == "train") return imos::cli::run_train(rest);
    throw imos::cli::UsageError("imos-learn: unknown command '" + command + "' (expected: train; see imos --help)");
  });
}
