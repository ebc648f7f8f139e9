// flextune merge: the parts of a sharded data set (dataset --shard i/n) into the whole.
#include "cli_common.hpp"
#include "commands.hpp"

#include <flextune/data/merge.hpp>

#include <cstdio>
#include <memory>

namespace flextune::cli {

namespace {

struct MergeCommandOptions {
  data::MergeOptions merge;
  std::vector<std::string> parts;
  std::string out;
  bool json = false;
};

void run_merge(MergeCommandOptions& opt) {
  opt.merge.out = opt.out;
  opt.merge.parts.assign(opt.parts.begin(), opt.parts.end());
  const data::MergeSummary s = data::merge(opt.merge);
  if (opt.json) {
    print_json({{"out", opt.out}, {"parts", s.parts}, {"n", s.rows}, {"unstable", s.unstable}});
  } else {
    std::printf("wrote %s: %zu patterns (%zu unstable) from %zu parts\n", opt.out.c_str(), s.rows,
                s.unstable, s.parts);
  }
}

}  // namespace

void add_merge_command(CLI::App& app) {
  auto opt = std::make_shared<MergeCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "merge",
      "combine the parts of a sharded data set (dataset --shard i/n) into the file the "
      "unsharded run writes");
  cmd->add_option("--out", opt->out, "CSV file of the whole data set (and its sidecar)")
      ->required();
  cmd->add_option("parts", opt->parts, "the parts' CSV files, 1/n to n/n in any order")->required();
  cmd->add_flag("--json", opt->json, "print a JSON summary");
  cmd->callback([opt] { run_merge(*opt); });
}

}  // namespace flextune::cli
