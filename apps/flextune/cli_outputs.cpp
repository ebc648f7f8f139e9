#include "cli_outputs.hpp"

#include <string>

namespace flextune::cli {

void refuse_empty_output_names(CLI::App& app) {
  // An empty value cannot mean "not given" (then the option is left out): for a required
  // output it would write nothing and succeed, for an optional one it would be ignored.
  const CLI::Validator non_empty(
      [](std::string& value) {
        return value.empty() ? std::string("empty file name (a file to write is wanted)")
                             : std::string();
      },
      "");
  for (CLI::App* cmd : app.get_subcommands([](CLI::App*) { return true; })) {
    for (const char* name : {"--out", "--csv", "--plot"}) {
      if (CLI::Option* option = cmd->get_option_no_throw(name)) option->check(non_empty);
    }
  }
}

}  // namespace flextune::cli
