// The evaluation table that ends a distributed run (docs/behaviour.md §6): the final checkpoint through
// `cemrrl eval`'s code (CheckpointMethod) when one loads, else the newest PolicyWeights
// received over DDS loaded into nn::Policy, acting deterministically.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/proto/config.pb.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/run/eval_methods.h"
#include "cemrrl/run/eval_table.h"

namespace cemrrl::run {

// The newest regular file in `dir` ("" if none): the learners' final checkpoint.
std::string NewestFileIn(const std::string& dir);

// config.eval's test episodes, `episodes` per pedestrian count, on the training scenario's
// name (open_field, circle_crossing, ...) with its default parameters: the episodes every
// end-of-training table plays, so the tables of one configuration compare.
EvalSpec FinalEvalSpec(const proto::RunConfig& config, int episodes);
// The spec's scenarios with the run's observation view (networks.nearest_pedestrians).
Result<std::vector<sim::WorldModel>> FinalEvalModels(const proto::RunConfig& config,
                                                     const EvalSpec& spec);
// What shares the table with the trained policy, on the same episodes: the ORCA baseline
// and, when eval.pretrained_policy is set and loads, that shipped policy.
std::vector<EvalMethod> ReferenceMethods(const proto::RunConfig& config);
// Stable: rows grouped by pedestrian count, methods in their order within a count.
void SortByPedestrians(std::vector<sim::EvalRow>* rows);

// Plays config.eval (humans list, seeds seed_offset + h·10⁶ + k) with `episodes` per
// pedestrian count, on the training scenario's name (open_field, circle_crossing, ...) with
// its default parameters. Rows, grouped by pedestrian count: the trained policy, the ORCA
// baseline and, when eval.pretrained_policy is set, that shipped policy. *source says what
// was evaluated. kUnavailable when neither a loadable checkpoint nor weights exist;
// pedestrian counts an attention policy cannot see are skipped.
Result<std::vector<sim::EvalRow>> EvaluateFinalPolicy(
    const proto::RunConfig& config, const std::string& checkpoint_dir,
    const std::optional<idl::PolicyWeightsMsg>& weights, int episodes, std::string* source);

}  // namespace cemrrl::run
