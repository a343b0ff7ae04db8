// `cemrrl config --config F [--algo A] [--set k=v]... [--resolved]`: the configuration a run
// of `train` / `launch` with the same flags would use, built by the same LoadRunConfig (so
// it is refused the same way), printed as text format that loads again with --config.
// --resolved writes every field, defaults included, and the scenario string's every
// parameter as the simulator resolves it.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "cemrrl/run/run_config.h"
#include "cemrrl/run/run_folder.h"

namespace cemrrl::deploy {

using run::AlgoFlagOf;
using run::AlgoHelp;
using run::LoadRunConfig;
using run::ReportError;
using run::ResolvedConfigText;
using run::kSetHelp;
namespace {

struct ConfigFlags {
  std::string config;
  std::string algo;
  std::vector<std::string> sets;
  bool resolved = false;
};

int Run(const ConfigFlags& f) {
  if (f.config.empty()) return ReportError("config", InvalidArgument("--config FILE is required"));
  Result<proto::RunConfig> config = LoadRunConfig(f.config, f.algo, f.sets);
  if (!config.ok()) return ReportError("config", config.status());
  // --resolved: the very text a run folder's config.pbtxt holds (run_folder.cc).
  std::string text;
  if (!f.resolved) {
    text = "# configuration (--algo " + AlgoFlagOf(*config) + ")\n" + idl::ConfigToText(*config);
  } else {
    Result<std::string> resolved = ResolvedConfigText(*config);
    if (!resolved.ok()) return ReportError("config", resolved.status());
    text = *resolved;
  }
  std::fputs(text.c_str(), stdout);
  return 0;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<ConfigFlags>();
  sub->add_option("--config", f->config, "Run configuration (.pbtxt)")->required();
  sub->add_option("--algo", f->algo, AlgoHelp());
  sub->add_option("--set", f->sets, kSetHelp);
  sub->add_flag("--resolved", f->resolved,
                "Every field with its default, and the scenario's every parameter");
  return [f] { return Run(*f); };
}

const CommandRegistrar kReg{"config",
                            "Print the configuration a run with these --config/--algo/--set "
                            "flags would use",
                            &SetUp,
                            "cemrrl config --config deploy/configs/tuned.pbtxt --algo cemrrl-att --resolved"};

}  // namespace
}  // namespace cemrrl::deploy
