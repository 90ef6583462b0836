// Commands served by another program installed beside `imos`: `imos bench` runs the Google
// Benchmark suite (imos_bench), `imos train` the learning binary (imos-learn, the only one that
// links libtorch, whose start-up alone costs ~0.65 s: the rest of the CLI stays torch-free).
#include <unistd.h>

#include <filesystem>
#include <vector>

#include "cli/commands.h"
#include "io/io_error.h"

namespace imos::cli {

int exec_sibling(const std::string& self, const std::string& program, const Argv& argv, const std::string& missing_hint) {
  const std::filesystem::path exe = std::filesystem::path(self).parent_path() / program;
  if (!std::filesystem::exists(exe)) throw IoError(exe.string() + ": not found (" + missing_hint + ")");
  std::vector<std::string> args{exe.string()};
  args.insert(args.end(), argv.begin(), argv.end());
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  execv(exe.c_str(), cargs.data());
  throw IoError(exe.string() + ": cannot execute");
}

}  // namespace imos::cli
