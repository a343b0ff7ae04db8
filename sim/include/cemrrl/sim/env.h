// One environment (model + state + its own RNG + ORCA solver + episode metrics) and a
// batch of them seeded base_seed + env_id (EnvPool), so runs are reproducible.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/sim/observation.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::sim {

class ResidualController;

// The settings of the pedestrians' ORCA solver in `model` (what Env steps them with).
OrcaParams PedestrianOrcaParams(const WorldModel& model);

// Per-episode metrics (docs/behaviour.md §6 uses them over successful episodes).
struct EpisodeMetrics {
  Outcome outcome = Outcome::kRunning;
  int steps = 0;
  double nav_time = 0.0;        // s, = steps · Δt
  double afe = 0.0;             // mean over steps of the followers' mean formation error, m
  double min_separation = 1e9;  // min over steps and robots of d_min, m
  std::array<double, kNumRobots> path_length{};  // m
  std::array<double, kNumRobots> ext_return{};   // undiscounted sum of extrinsic rewards
  int numerical_errors = 0;     // steps that hit NaN/Inf (the episode ended there)
  // Robots that collided (bit i = robot i) with a pedestrian / with another robot.
  int hit_pedestrian = 0, hit_robot = 0;
};

class Env {
 public:
  // Seeds the env's Rng with `seed` and starts the first episode (Reset()).
  Env(WorldModel model, uint64_t seed);
  ~Env();

  // Starts a new episode (and draws its first perceptions).
  void Reset();
  // Steps the world; updates metrics and draws the next perceptions. Precondition:
  // !done(). With model().residual_scale > 0, `action` is the residual (WorldModel).
  StepResult Step(const JointAction& action);
  bool done() const { return state_.outcome != Outcome::kRunning; }

  // Views of the current perceptions (see observation.h for sizes).
  void MlpObs(int robot, std::span<float> out) const;
  void AttentionObs(int robot, std::span<float> out) const;
  void JointObs(std::span<float> out) const;
  // What robot i perceives this step (the source of its views): with
  // model().perception_filter < 1, its tracker's estimate.
  const Perception& perception(int robot) const { return perception_[robot]; }
  int mlp_obs_dim() const { return MlpObsDim(model_.k_nearest); }
  int attention_obs_dim() const { return kSelfDim + (2 + model_.num_humans) * kRowDim; }

  const WorldModel& model() const { return model_; }
  const WorldState& state() const { return state_; }
  WorldState& mutable_state() { return state_; }  // tests and the baseline only
  const EpisodeMetrics& metrics() const { return metrics_; }
  Rng& rng() { return rng_; }
  const OrcaSolver& orca() const { return orca_; }

 private:
  void Perceive();
  WorldModel model_;
  WorldState state_;
  Rng rng_;
  OrcaSolver orca_;
  std::array<Perception, kNumRobots> perception_;
  Perception measured_;  // the raw perception while a tracker runs (scratch)
  EpisodeMetrics metrics_;
  std::unique_ptr<ResidualController> residual_;  // residual mode only
  TrackerSettings tracker_;  // PerceptionTrackerOf(model_), used while perception_filter < 1
};

// Each robot's tracked perception of an env (WorldModel::perception_filter's tracker), kept
// outside it: a policy trained with a tracker that plays in a world without one (evaluation)
// runs its own and gets exactly the estimates its training env gave it.
class PerceptionTracker {
 public:
  // PerceptionTrackerOf(the training world) gives a policy the estimates it was trained on.
  explicit PerceptionTracker(const TrackerSettings& settings);
  // The estimates for env's current step, from env.perception(): updated once per env step,
  // restarted at an episode's first step, on another env or after a skipped step.
  const std::array<Perception, kNumRobots>& Track(const Env& env);
  // Robot r's views of the estimates (the Env::MlpObs / AttentionObs layouts).
  void MlpObs(const Env& env, int robot, std::span<float> out);
  void AttentionObs(const Env& env, int robot, std::span<float> out);
  // The view a policy reads (attention or MLP); with gain 1, the env's own view, uncopied.
  void PolicyObs(const Env& env, int robot, bool attention, std::span<float> out);

 private:
  TrackerSettings settings_;
  std::array<Perception, kNumRobots> estimate_;
  const Env* env_ = nullptr;
  int step_ = -1;
};

// K environments; env i is seeded base_seed + i.
class EnvBatch {
 public:
  EnvBatch(const WorldModel& model, int k, uint64_t base_seed);
  int size() const { return static_cast<int>(envs_.size()); }
  Env& env(int i) { return *envs_[i]; }
  void ResetAll();

 private:
  std::vector<std::unique_ptr<Env>> envs_;
};

}  // namespace cemrrl::sim
