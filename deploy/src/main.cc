// `cemrrl`: one front-end for every CEMRRL command (train, actor, learner, eval, render,
// bench). Each subcommand is defined in its own cmd_*.cc.
#include <algorithm>
#include <map>

#include "command.h"
#include "cemrrl/base/logging.h"
#include "cemrrl/run/run_folder.h"
#include "cemrrl/run/version.h"

namespace cemrrl::deploy {

using run::SetCommandLine;
using run::kGitDescribe;
using run::kVersion;
std::vector<CommandInfo>& Commands() {
  static std::vector<CommandInfo> commands;
  return commands;
}
}  // namespace cemrrl::deploy

int main(int argc, char** argv) {
  using namespace cemrrl::deploy;
  SetCommandLine(argc, argv);  // run.txt records how a run was started
  CLI::App app{"CEMRRL: multi-robot social formation navigation, distributed over DDS"};
  app.require_subcommand(1);
  const std::string git = *kGitDescribe ? std::string(" (git ") + kGitDescribe + ")" : "";
  app.set_version_flag("--version", std::string("cemrrl ") + kVersion + git,
                       "Print the version and the git revision it was built from");
  auto& commands = Commands();
  std::sort(commands.begin(), commands.end(),
            [](const CommandInfo& a, const CommandInfo& b) { return a.name < b.name; });
  std::map<CLI::App*, std::function<int()>> runners;
  for (const CommandInfo& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = c.set_up(sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  for (auto& [sub, run] : runners) {
    if (sub->parsed()) {
      cemrrl::InitLogging(sub->get_name());
      return run();
    }
  }
  return 2;
}
