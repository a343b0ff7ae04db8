// Trained-policy evaluation: the checkpoint's three actors, acting deterministically
// (a = tanh(mu); MR-Att-RL: the greedy action of its Q-network) on the observation view they
// were trained with.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

#include <spdlog/spdlog.h>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/learner_checkpoint.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/observation.h"
#include "cemrrl/sim/scenario.h"
#include "cemrrl/run/eval_methods.h"

namespace cemrrl::run {

Result<std::string> RunFolderPolicy(const std::string& run_dir) {
  const std::string best = run_dir + "/checkpoints/best.ckpt";
  std::error_code ec;
  if (std::filesystem::is_regular_file(best, ec)) return best;
  Result<std::string> newest = learner::FindLearnerCheckpoint(run_dir, false, true);
  if (!newest.ok()) return NotFound("run folder '" + run_dir + "': no checkpoint with a policy in it");
  return newest;
}

namespace {

std::string AblationName(proto::RunConfig::Ablation ablation) {
  switch (ablation) {
    case proto::RunConfig::EB_PE: return "EB-PE";
    case proto::RunConfig::NF_PE: return "NF-PE";
    case proto::RunConfig::NF_EB: return "NF-EB";
    default: return "";
  }
}

std::string AlgorithmName(const proto::RunConfig& c) {
  if (c.ablation() != proto::RunConfig::NONE) {
    // Apart from CEMRRL's, so that a table over seeds never averages the two encoders.
    return AblationName(c.ablation()) + (idl::IsAttention(c.algorithm()) ? "-Att" : "");
  }
  switch (c.algorithm()) {
    case proto::RunConfig::MR_SAC: return "MR-SAC";
    case proto::RunConfig::CEMRRL_ATT: return "CEMRRL-Att";
    case proto::RunConfig::MR_SAC_ATT: return "MR-SAC-Att";
    case proto::RunConfig::MR_ATT_RL: return "MR-Att-RL";
    default: return "CEMRRL";
  }
}

}  // namespace

std::string MethodName(const proto::RunConfig& c) {
  const Result<sim::WorldModel> world = sim::MakeScenario(c.scenario());
  const bool residual = world.ok() && world->residual_scale > 0.0;
  return AlgorithmName(c) + (residual ? " (residual)" : "");
}

namespace {

// Per-scenario policies: the attention view's row count follows the pedestrian count (the
// encoder's parameters do not depend on it); the MLP view keeps the trained K nearest.
struct TrainedPolicy {
  std::array<std::unique_ptr<nn::Policy>, sim::kNumRobots> robots;
  bool attention = false;
  std::vector<float> obs;
  std::array<float, sim::kActionDim> action{};
  // A residual policy's actions correct the scripted controller (WorldModel::residual_scale).
  std::unique_ptr<sim::ResidualController> residual;
  double residual_scale = 0.0;
  // Trained on tracked perceptions (WorldModel::perception_filter < 1): the policy tracks
  // its own; gain 1 reads the env's views.
  std::unique_ptr<sim::PerceptionTracker> tracker;

  sim::JointAction Act(const sim::Env& env) {
    sim::JointAction joint{};
    for (int r = 0; r < sim::kNumRobots; ++r) {
      tracker->PolicyObs(env, r, attention, obs);
      float log_prob = 0;
      robots[r]->Act(obs, nullptr, /*deterministic=*/true, action, &log_prob);
      for (int k = 0; k < sim::kActionDim; ++k) joint[r * sim::kActionDim + k] = action[k];
    }
    return residual ? residual->Executed(env, joint, residual_scale) : joint;
  }
};

}  // namespace

Result<EvalMethod> CheckpointMethod(const std::string& path) {
  CEMRRL_ASSIGN_OR_RETURN(proto::Checkpoint read, idl::ReadCheckpoint(path));
  auto ck = std::make_shared<const proto::Checkpoint>(std::move(read));
  auto in_file = [path](const Status& s) {
    return Status(s.code(), "--checkpoint '" + path + "': " + s.message());
  };
  Result<learner::TrainOptions> trained = learner::MakeTrainOptions(ck->config());
  if (!trained.ok()) return in_file(trained.status());
  // Fail now (not at the first scenario) on a checkpoint whose actors do not fit its config.
  Result<nn::PolicyWeights> weights = learner::PolicyWeightsFromCheckpoint(*ck, trained->actor);
  if (!weights.ok()) return in_file(weights.status());
  for (int r = 0; r < sim::kNumRobots; ++r) {
    const std::vector<float>& v = weights->robots[r];
    if (!std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); })) {
      spdlog::warn("--checkpoint '{}': robot {}'s policy has non-finite weights (a diverged "
                   "run); its actions are NaN, so every episode will fail", path, r);
    }
  }
  const learner::TrainOptions opts = *trained;
  EvalMethod m;
  m.name = MethodName(ck->config());
  m.make = [ck, opts, in_file](const sim::WorldModel& model) -> Result<EvalPolicy> {
    CEMRRL_RETURN_IF_ERROR(PlainTestWorld(model));
    sim::WorldModel world = model;
    world.k_nearest = opts.world.k_nearest;
    world.residual_mode = opts.world.residual_mode;  // how its controller takes its actions
    nn::ActorConfig config = opts.actor;
    if (opts.attention) {
      config.encoder.rows = 2 + world.num_humans;
      config.encoder.obs_dim = sim::kSelfDim + config.encoder.rows * sim::kRowDim;
    }
    Result<nn::PolicyWeights> w = learner::PolicyWeightsFromCheckpoint(*ck, config);
    if (!w.ok()) return in_file(w.status());
    auto policy = std::make_shared<TrainedPolicy>();
    policy->attention = opts.attention;
    policy->obs.resize(config.encoder.obs_dim);
    policy->tracker =
        std::make_unique<sim::PerceptionTracker>(sim::PerceptionTrackerOf(opts.world));
    if (opts.world.residual_scale > 0.0) {
      policy->residual = std::make_unique<sim::ResidualController>(
          world, sim::ControllerTrackerOf(opts.world), sim::ControllerParams(opts.world));
      policy->residual_scale = opts.world.residual_scale;
    }
    for (int r = 0; r < sim::kNumRobots; ++r) {
      policy->robots[r] = std::make_unique<nn::Policy>(config);
      CEMRRL_RETURN_IF_ERROR(policy->robots[r]->LoadValues(w->robots[r], w->fingerprint));
    }
    return EvalPolicy([policy](const sim::Env& env) { return policy->Act(env); });
  };
  return m;
}

}  // namespace cemrrl::run
