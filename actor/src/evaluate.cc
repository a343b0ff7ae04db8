#include "cemrrl/actor/evaluate.h"

#include <array>
#include <memory>
#include <span>

#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/observation.h"

namespace cemrrl::actor {

nn::ActorConfig PolicyConfigFor(const nn::ActorConfig& trained, const sim::WorldModel& model) {
  nn::ActorConfig c = trained;
  if (c.encoder.attention) {
    c.encoder.rows = 2 + model.num_humans;
    c.encoder.obs_dim = c.encoder.self_dim + c.encoder.rows * c.encoder.row_dim;
  }
  return c;
}

Result<std::vector<sim::EpisodeMetrics>> EvaluatePolicy(
    const sim::WorldModel& model, const nn::ActorConfig& trained,
    const nn::PolicyWeights& weights, int episodes, uint64_t seed,
    const std::function<void(int, int)>& progress) {
  const nn::ActorConfig config = PolicyConfigFor(trained, model);
  if (!config.encoder.attention && config.encoder.obs_dim != sim::MlpObsDim(model.k_nearest)) {
    return InvalidArgument("evaluation: policy obs_dim " + std::to_string(config.encoder.obs_dim) +
                           " != the scenario's MLP view " +
                           std::to_string(sim::MlpObsDim(model.k_nearest)));
  }
  std::array<std::unique_ptr<nn::Policy>, nn::kRobots> policies;
  for (int r = 0; r < nn::kRobots; ++r) {
    policies[r] = std::make_unique<nn::Policy>(config);
    CEMRRL_RETURN_IF_ERROR(policies[r]->LoadValues(weights.robots[r], weights.fingerprint));
  }
  const int od = config.encoder.obs_dim;
  std::vector<float> obs(od);
  std::array<float, nn::kActionDim> a{};
  auto act = [&](const sim::Env& env) {
    sim::JointAction action{};
    for (int r = 0; r < nn::kRobots; ++r) {
      if (config.encoder.attention) {
        env.AttentionObs(r, obs);
      } else {
        env.MlpObs(r, obs);
      }
      float log_prob = 0.0f;
      policies[r]->Act(obs, nullptr, /*deterministic=*/true, a, &log_prob);
      for (int k = 0; k < nn::kActionDim; ++k) action[r * nn::kActionDim + k] = a[k];
    }
    return action;
  };
  return sim::RunEpisodes(model, episodes, seed, act, progress);
}

}  // namespace cemrrl::actor
