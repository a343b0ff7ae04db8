// One finished training episode as `cemrrl train` reports it, in one process
// (InProcessTrainer) or distributed (the actor-critic learner's side, joined by the launcher
// with the actor's EpisodeStats). Kept apart from inproc.h so the learner process, which
// never sees the rollout actor, writes the same rows.
#pragma once

#include <array>
#include <cstdint>

#include "cemrrl/learner/ac_learner.h"
#include "cemrrl/learner/intrinsic.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::learner {

// One finished training episode, for progress lines and metrics.
struct EpisodeReport {
  int64_t episode = 0;             // 0-based index in the run
  int steps = 0;
  sim::Outcome outcome = sim::Outcome::kRunning;
  double nav_time = 0, afe = 0;    // s, m (sim::EpisodeMetrics)
  int hit_pedestrian = 0, hit_robot = 0;  // bit i: robot i collided with a pedestrian / robot
  std::array<double, kRobots> ext_return{};  // undiscounted, per robot
  double ext_return_sum = 0;       // over robots
  double mean_r_int = 0;           // per step
  double mean_novelty = 0, mean_bonus = 0, mean_entropy = 0;  // r_int's terms, per step
  int64_t policy_version = 0;      // weights the episode was played with
  int64_t ac_updates = 0, intrinsic_updates = 0;  // totals so far
  AcReport ac;                     // this episode's actor-critic updates (losses, lr)
  IntrinsicStats intrinsic;        // last intrinsic update (losses, beta)
  double beta = 0;
  std::array<double, kRobots> alpha{};  // per-robot SAC temperature (current)
  double fast_lr = 0;              // kappa_f + base at the current version
  // Wall time of this episode's parts, s: env + policy forward, r_int scoring, intrinsic
  // updates, actor-critic updates (includes weight export).
  double env_seconds = 0, score_seconds = 0, intrinsic_update_seconds = 0, ac_seconds = 0;
};

}  // namespace cemrrl::learner
