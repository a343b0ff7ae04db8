// The run configuration as every command builds it: the .pbtxt, then --algo, then each
// --set in order, checked down to the scenario string before anything is started or any
// run folder is created. Also the one spelling of each method on the command line.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::run {

// A method as --algo names it, and the config fields it stands for (the ablations are
// CEMRRL with a term of r_int switched off).
struct AlgoName {
  const char* flag;  // "mr-sac"
  proto::RunConfig::Algorithm algorithm;
  proto::RunConfig::Ablation ablation;
};
std::span<const AlgoName> AlgoNames();

// "cemrrl, mr-sac, cemrrl-att, mr-sac-att, mr-att-rl, eb-pe, nf-pe, nf-eb".
std::string AlgoChoices();

// The --algo overrides ("algorithm=MR_SAC", "ablation=NONE"); {} for "". The config's enum
// names are accepted too, in any case and with '_' for '-' (MR_SAC, cemrrl_att, EB_PE).
// InvalidArgument listing the valid names otherwise.
Result<std::vector<std::string>> AlgoOverrides(std::string_view algo);

// Help of --set and --algo, the same in every command that takes them.
inline constexpr const char* kSetHelp =
    "Override a config field, a.b=value, or a scenario parameter, scenario.humans=7 "
    "(repeatable; in order after the file and --algo, scenario.* last)";
std::string AlgoHelp();

// The --algo name of a config's method.
std::string AlgoFlagOf(const proto::RunConfig& config);

// --algo's overrides followed by `sets`.
Result<std::vector<std::string>> RunOverrides(std::string_view algo,
                                              std::span<const std::string> sets);

// What every component will make of the config (learner::MakeTrainOptions: the scenario
// string through sim::MakeScenario, its profile, the observation sizes): the checks a child
// process would otherwise fail on after the launcher started it.
Status CheckRunnable(const proto::RunConfig& config);

// LoadConfig(path, RunOverrides(algo, sets)), then CheckRunnable.
Result<proto::RunConfig> LoadRunConfig(const std::string& path, std::string_view algo,
                                       std::span<const std::string> sets);

}  // namespace cemrrl::run
