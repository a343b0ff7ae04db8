// Evaluation of published weights (docs/behaviour.md §6): deterministic actions a = tanh(mu)
// of the three decentralised policies, episode k seeded seed + k (sim::RunEpisodes' scheme),
// so the same weights on the same scenario give the same table.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/nn/experience.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/env.h"

namespace cemrrl::actor {

// The policy configuration for `model`: the trained config with the attention row count
// (and obs_dim) adapted to model.num_humans (attention weights do not depend on it); the
// MLP view is unchanged (K nearest pedestrians).
nn::ActorConfig PolicyConfigFor(const nn::ActorConfig& trained, const sim::WorldModel& model);

// Plays `episodes` test episodes of `model` with `weights` (architecture `trained`).
// FailedPrecondition / InvalidArgument when the weights do not fit the architecture.
Result<std::vector<sim::EpisodeMetrics>> EvaluatePolicy(
    const sim::WorldModel& model, const nn::ActorConfig& trained,
    const nn::PolicyWeights& weights, int episodes, uint64_t seed,
    const std::function<void(int done, int total)>& progress = {});

}  // namespace cemrrl::actor
