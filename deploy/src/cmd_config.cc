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
#include "cemrrl/learner/options.h"
#include "cemrrl/sim/scenario.h"
#include "cli_util.h"
#include "command.h"
#include "run_config.h"

namespace cemrrl::deploy {
namespace {

struct ConfigFlags {
  std::string config;
  std::string algo;
  std::vector<std::string> sets;
  bool resolved = false;
};

// Comment lines: the output stays a loadable config, and k_nearest shows the value the run
// uses (networks.nearest_pedestrians replaces the scenario's).
Result<std::string> ResolvedScenario(const proto::RunConfig& config) {
  CEMRRL_ASSIGN_OR_RETURN(learner::TrainOptions train, learner::MakeTrainOptions(config));
  std::string out = "\n# scenario \"" + config.scenario() +
                    "\" resolved (`cemrrl scenarios` explains each parameter):\n";
  for (const sim::ScenarioParam& p : sim::ScenarioParameters()) {
    Result<std::string> v = sim::ScenarioParamValue(train.world, p.name);
    out += "#   " + p.name + "=" + (v.ok() ? *v : "-") + "\n";
  }
  return out;
}

int Run(const ConfigFlags& f) {
  if (f.config.empty()) return ReportError("config", InvalidArgument("--config FILE is required"));
  Result<proto::RunConfig> config = LoadRunConfig(f.config, f.algo, f.sets);
  if (!config.ok()) return ReportError("config", config.status());
  std::string text = "# " + std::string(f.resolved ? "effective configuration, every field"
                                                   : "configuration") +
                     " (--algo " + AlgoFlagOf(*config) + ")\n";
  if (!f.resolved) {
    text += idl::ConfigToText(*config);
  } else {
    text += idl::ConfigToTextWithDefaults(*config);
    Result<std::string> scenario = ResolvedScenario(*config);
    if (!scenario.ok()) return ReportError("config", scenario.status());
    text += *scenario;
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
                            &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
