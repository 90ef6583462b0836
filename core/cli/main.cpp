// The `imos` command line. Exit status 0 on success; otherwise one clear line on stderr and a
// non-zero status (1 for errors, 2 for usage).
#include <unistd.h>

#include <climits>
#include <iostream>
#include <string>

#include "cli/args.h"
#include "cli/commands.h"
#include "io/io_error.h"

namespace {

const char* kUsage =
    "usage: imos <command> [options]\n"
    "\n"
    "commands:\n"
    "  intents                   the intent vocabulary\n"
    "  objects [--intent I]      the object catalog (objects supporting intent I)\n"
    "  objects add NAME FILE     add an artist's prop from a mesh file\n"
    "  objects export NAME --out FILE.obj [--vertices N]\n"
    "  dataset make --out DIR    write the procedural default dataset\n"
    "  dataset import-grab ROOT --out DIR\n"
    "  dataset import-bvh FILE --intent I --object O --out FILE.npz\n"
    "  synthesize --intent I --object O --out FILE.glb|FILE.npz\n"
    "            [--seed N --samples K --fps F --seconds S --betas b0,...,b9 --model FILE --body FILE]\n"
    "  train --data DIR --out FILE [--epochs N --preset compact|paper ...]\n"
    "  body info [--body FILE]   load and validate an SMPL-X-format body file, print a summary\n"
    "  bench [benchmark flags]   run the benchmarks (ms per frame, throughput)\n"
    "  version                   print the version\n";

std::string self_path(const char* argv0) {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  return n > 0 ? std::string(buf, n) : std::string(argv0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string command = argv[1];
  const imos::cli::Argv rest(argv + 2, argv + argc);
  return imos::cli::run_reporting_errors([&]() -> int {
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << kUsage;
      return 0;
    }
    if (command == "version" || command == "--version") {
      std::cout << "imos " << IMOS_VERSION_STRING << "\n";
      return 0;
    }
    if (command == "body") return imos::cli::run_body(rest);
    if (command == "intents") return imos::cli::run_intents(rest);
    if (command == "objects") return imos::cli::run_objects(rest);
    if (command == "dataset") return imos::cli::run_dataset(rest);
    if (command == "synthesize") return imos::cli::run_synthesize(rest);
    if (command == "train") {
      imos::cli::Argv learn{"train"};
      learn.insert(learn.end(), rest.begin(), rest.end());
      return imos::cli::exec_sibling(self_path(argv[0]), "imos-learn", learn,
                                     "training needs the learning stages: configure with IMOS_WITH_TORCH=ON");
    }
    if (command == "bench") {
      return imos::cli::exec_sibling(self_path(argv[0]), "imos_bench", rest, "build the imos_bench target");
    }
    throw imos::cli::UsageError("unknown command '" + command + "' (see imos --help)");
  });
}
