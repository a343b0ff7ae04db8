// The test-episode loop behind every evaluation table: `cemrrl eval` and the table at the
// end of a training run play their methods through it, so their rows are comparable (same
// scenarios, same test seeds).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/run/eval_methods.h"

namespace cemrrl::run {

struct EvalSpec {
  std::string scenario = "circle_crossing";  // humans= and profile= are appended
  std::vector<int> humans = {5, 7, 9};
  int episodes = 1000;
  std::string profile = "paper";
  uint64_t seed = sim::kEvalSeedBase;  // pedestrian count h plays seeds seed + h·10⁶ + k
};

// Every pedestrian count's scenario, built before anything is played: a bad scenario must
// not surface after the first count's thousand episodes. InvalidArgument naming the spec.
Result<std::vector<sim::WorldModel>> BuildEvalModels(const EvalSpec& spec);

// Plays every (method, pedestrian count) pair: rows method by method, in the order given,
// with a progress line when `progress` is set. A method that cannot play a scenario (an
// attention policy with a fixed row count) fails the call, or with skip_unplayable is left
// out of that scenario with a warning.
Result<std::vector<sim::EvalRow>> PlayMethods(const EvalSpec& spec,
                                              const std::vector<sim::WorldModel>& models,
                                              std::vector<EvalMethod>& methods, bool progress,
                                              bool skip_unplayable = false);

// Rows of the same method and pedestrian count (several seeds of one method) become one
// row over seeds (sim::AcrossSeeds); the others stay as they are, in first-seen order.
std::vector<sim::EvalRow> MeanOverSeeds(const std::vector<sim::EvalRow>& rows);

// The scenario's registered name without its parameters: "open_field" of
// "open_field(profile=paper,reward_success=25)".
std::string ScenarioName(const std::string& spec);

// One line under a table: what the columns mean.
std::string EvalLegend(bool over_seeds);

}  // namespace cemrrl::run
