// Env: one world with its own RNG, ORCA solver, perceptions and episode metrics.
#include "cemrrl/sim/env.h"

#include <algorithm>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/baseline.h"

namespace cemrrl::sim {
OrcaParams PedestrianOrcaParams(const WorldModel& model) {
  // The solver integrates over the simulation step, whatever the scenario set it to.
  OrcaParams p = model.orca;
  p.time_step = model.time_step;
  return p;
}

Env::Env(WorldModel model, uint64_t seed)
    : model_(std::move(model)), rng_(seed), orca_(PedestrianOrcaParams(model_)),
      tracker_(PerceptionTrackerOf(model_)) {
  if (model_.residual_scale > 0.0) {
    // Its filter runs on the env's perceptions, already tracked when perception_filter < 1
    // (the scenario refuses both filters at once).
    residual_ = std::make_unique<ResidualController>(
        model_,
        TrackerSettings{model_.residual_filter, model_.tracker_prediction,
                        model_.tracker_self_along_heading},
        ControllerParams(model_));
  }
  Reset();
}

Env::~Env() = default;

void Env::Reset() {
  ResetWorld(model_, rng_, &state_);
  metrics_ = EpisodeMetrics{};
  Perceive();
}

void Env::Perceive() {
  Rng* noise = model_.obs_noise > 0.0 ? &rng_ : nullptr;
  // The tracker starts from the raw perception at each episode's first step.
  const bool track = model_.perception_filter < 1.0 && state_.step > 0;
  for (int i = 0; i < kNumRobots; ++i) {
    sim::Perceive(model_, state_, i, noise, track ? &measured_ : &perception_[i]);
    if (track) {
      TrackPerception(measured_, tracker_, i, model_.time_step, &perception_[i]);
    }
  }
}

StepResult Env::Step(const JointAction& action) {
  CEMRRL_CHECK(!done());
  std::array<Vec2, kNumRobots> before;
  for (int i = 0; i < kNumRobots; ++i) before[i] = state_.robots[i].position;

  const StepResult res =
      residual_ ? StepWorld(model_, residual_->Executed(*this, action, model_.residual_scale),
                            rng_, &orca_, &state_)
                : StepWorld(model_, action, rng_, &orca_, &state_);

  // Metrics: AFE is a running mean over steps of the followers' mean formation error.
  EpisodeMetrics& m = metrics_;
  m.steps += 1;
  m.nav_time = m.steps * model_.time_step;
  if (res.numerical_error) {
    m.numerical_errors += 1;
  } else {
    const double step_fe = 0.5 * (res.formation_error[0] + res.formation_error[1]);
    m.afe += (step_fe - m.afe) / m.steps;
    for (int i = 0; i < kNumRobots; ++i) {
      m.min_separation = std::min(m.min_separation, res.d_min[i]);
      m.path_length[i] += Norm(state_.robots[i].position - before[i]);
      m.ext_return[i] += res.rewards[i];
    }
  }
  m.outcome = res.outcome;
  m.hit_pedestrian |= res.hit_pedestrian;
  m.hit_robot |= res.hit_robot;
  Perceive();
  return res;
}

void Env::MlpObs(int robot, std::span<float> out) const {
  CEMRRL_CHECK(robot >= 0 && robot < kNumRobots);
  MlpView(state_, perception_[robot], robot, model_.k_nearest, out);
}

void Env::AttentionObs(int robot, std::span<float> out) const {
  CEMRRL_CHECK(robot >= 0 && robot < kNumRobots);
  AttentionView(state_, perception_[robot], robot, out);
}

void Env::JointObs(std::span<float> out) const {
  JointView(state_, perception_, out);
}

PerceptionTracker::PerceptionTracker(const TrackerSettings& settings) : settings_(settings) {
  CEMRRL_CHECK(settings_.gain > 0.0 && settings_.gain <= 1.0);
}

const std::array<Perception, kNumRobots>& PerceptionTracker::Track(const Env& env) {
  const int step = env.state().step;
  if (&env == env_ && step == step_) return estimate_;
  const bool restart = step == 0 || &env != env_ || step != step_ + 1 || settings_.gain == 1.0;
  for (int i = 0; i < kNumRobots; ++i) {
    if (restart) {
      estimate_[i] = env.perception(i);
    } else {
      TrackPerception(env.perception(i), settings_, i, env.model().time_step, &estimate_[i]);
    }
  }
  env_ = &env;
  step_ = step;
  return estimate_;
}

void PerceptionTracker::MlpObs(const Env& env, int robot, std::span<float> out) {
  CEMRRL_CHECK(robot >= 0 && robot < kNumRobots);
  MlpView(env.state(), Track(env)[robot], robot, env.model().k_nearest, out);
}

void PerceptionTracker::AttentionObs(const Env& env, int robot, std::span<float> out) {
  CEMRRL_CHECK(robot >= 0 && robot < kNumRobots);
  AttentionView(env.state(), Track(env)[robot], robot, out);
}

void PerceptionTracker::PolicyObs(const Env& env, int robot, bool attention,
                                  std::span<float> out) {
  if (settings_.gain == 1.0) {
    if (attention) {
      env.AttentionObs(robot, out);
    } else {
      env.MlpObs(robot, out);
    }
  } else if (attention) {
    AttentionObs(env, robot, out);
  } else {
    MlpObs(env, robot, out);
  }
}

EnvBatch::EnvBatch(const WorldModel& model, int k, uint64_t base_seed) {
  CEMRRL_CHECK(k >= 0);
  envs_.reserve(k);
  for (int i = 0; i < k; ++i) {
    envs_.push_back(std::make_unique<Env>(model, base_seed + static_cast<uint64_t>(i)));
  }
}

void EnvBatch::ResetAll() {
  for (auto& e : envs_) e->Reset();
}

}  // namespace cemrrl::sim
