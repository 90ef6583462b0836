// A small command-line parser for the `imos` subcommands: `--name value`, `--flag`, positionals.
// Unknown options and missing values throw imos::UsageError, which main() prints as one line.
#ifndef IMOS_CLI_ARGS_H_
#define IMOS_CLI_ARGS_H_

#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace imos::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  /// `options` take a value, `flags` don't; anything else starting with "--" is an error.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& options,
       const std::set<std::string>& flags = {});
  bool has(const std::string& name) const { return values_.count(name) || flags_.count(name); }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  std::string require(const std::string& name) const;
  double get_double(const std::string& name, double fallback) const;
  long long get_int(const std::string& name, long long fallback) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positional_;
};

/// Runs a command and turns what it throws into the CLI's contract: one line on stderr
/// ("imos: ..." for usage, "imos: error: ..." otherwise) and exit status 2 or 1.
int run_reporting_errors(const std::function<int()>& command);

}  // namespace imos::cli

#endif  // IMOS_CLI_ARGS_H_
