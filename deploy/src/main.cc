// `cemrrl`: one front-end for every CEMRRL command (train, actor, learner, eval, render,
// bench). Each subcommand is defined in its own cmd_*.cc.
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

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

namespace {

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// "unknown flag '--episode'; did you mean '--episodes'?" for the first unexpected flag of
// the chosen subcommand, when one of its flags is within a third of its length; "" if none.
std::string NearestFlag(CLI::App& app) {
  CLI::App* sub = nullptr;
  for (CLI::App* c : app.get_subcommands()) sub = c;  // the one chosen
  if (sub == nullptr) return "";
  std::vector<std::string> extras = sub->remaining();
  const std::vector<std::string> top = app.remaining();
  extras.insert(extras.end(), top.begin(), top.end());
  for (const std::string& extra : extras) {
    if (extra.rfind("--", 0) != 0) continue;
    const std::string flag = extra.substr(0, extra.find('='));
    std::string best;
    size_t best_distance = flag.size() / 3 + 1;
    for (const CLI::Option* o : sub->get_options()) {
      for (const std::string& name : o->get_lnames()) {
        const size_t d = EditDistance(flag, "--" + name);
        if (d < best_distance) best_distance = d, best = "--" + name;
      }
    }
    std::string line = "cemrrl " + sub->get_name() + ": unknown flag '" + flag + "'";
    if (!best.empty()) line += "; did you mean '" + best + "'?";
    return line;
  }
  return "";
}

}  // namespace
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
    sub->footer("Example:\n  " + c.example);
    runners[sub] = c.set_up(sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ExtrasError& e) {
    const std::string nearest = NearestFlag(app);
    if (nearest.empty()) return app.exit(e) == 0 ? 0 : 2;
    std::fprintf(stderr, "%s\n", nearest.c_str());
    return 2;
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
