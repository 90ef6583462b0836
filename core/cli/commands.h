// The `imos` subcommands, one function each; argv excludes the program and subcommand names.
// Each returns the exit status; errors are thrown and reported by main().
#ifndef IMOS_CLI_COMMANDS_H_
#define IMOS_CLI_COMMANDS_H_

#include <string>
#include <vector>

namespace imos::cli {

using Argv = std::vector<std::string>;

int run_body(const Argv& argv);     ///< imos body info ...            (body_commands.cpp)
int run_intents(const Argv& argv);  ///< imos intents                   (objects_commands.cpp)
int run_objects(const Argv& argv);  ///< imos objects [--intent I] | objects add NAME FILE
int run_dataset(const Argv& argv);  ///< imos dataset make|import-grab|import-bvh (dataset_commands.cpp)
int run_dataset_make(const Argv& argv);         ///< (dataset_make.cpp)
int run_dataset_import_grab(const Argv& argv);  ///< (dataset_grab.cpp)
int run_dataset_import_bvh(const Argv& argv);   ///< (dataset_bvh.cpp)
int run_synthesize(const Argv& argv);  ///< imos synthesize ... (synthesize_command.cpp)
int run_train(const Argv& argv);    ///< imos-learn train ... (learn/train_command.cpp; links libtorch)

/// Replaces this process by `program` (found beside `self`, this executable) with `argv`; never
/// returns. Throws IoError naming the program, with `missing_hint`, when it is not there.
int exec_sibling(const std::string& self, const std::string& program, const Argv& argv, const std::string& missing_hint);

}  // namespace imos::cli

#endif  // IMOS_CLI_COMMANDS_H_
