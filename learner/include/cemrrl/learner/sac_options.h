// Configuration and per-update statistics of the multi-robot SAC learner (docs/behaviour.md §5.2), shared
// by MR-SAC, CEMRRL and the ablations: they differ only in `entropy_in_reward` and in what
// the caller puts into Batch::r_int.
#pragma once

#include <cstdint>
#include <vector>

#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/critic_style.h"
#include "cemrrl/nn/adam.h"
#include "cemrrl/nn/attention.h"

namespace cemrrl::learner {

// How an actor imitates teacher actions (CloneLoss).
enum class CloneObjective { kLikelihood, kSquaredError };

struct SacOptions {
  Dims dims;                               // obs_dim (+ att_rows, self_dim, row_dim)
  std::vector<int> actor_hidden = {256, 256};
  std::vector<int> critic_hidden = {256, 256};
  CriticStyle critic_style;                // paper: one trunk, two heads, no LayerNorm
  bool attention = false;                  // -Att: encoders in actor and critic (own weights)
  nn::AttentionShape attention_shape;      // d = 64, 4 heads, FFN 256
  double gamma_step = 0.99;                // per-step discount: 0.99^0.25 (paper) / 0.99 (ref)
  double tau = 0.005;                      // Polyak rate of the target critics
  double reward_scale = 1.0;               // s: 1 (paper) / 10 (reference)
  double initial_alpha = 0.01;             // alpha_i init: 0.01 (paper) / 1.0 (reference)
  double target_entropy = -2.0;            // H-bar per robot (2 action dims)
  // Residual control (the scenario's residual_scale > 0): the actors' mean outputs start at
  // zero, so the deterministic team starts as the scripted controller, not as a random
  // correction to it (Residual Policy Learning's zero-initialised residual).
  bool zero_initial_mean = false;
  // CEMRRL: the entropy bonus is already inside r_int (c_s = -beta log pi), so the critic
  // target has no -alpha log pi term, the actor loss uses beta, and alpha is not learned.
  // false: MR-SAC and the NF-EB ablation (SAC's own temperature).
  bool entropy_in_reward = false;
  // Ours (docs/behaviour.md §8.1; the paper: false). true: for a follower the episode's end at the leader's goal is a
  // truncation, not a terminal state: its formation task goes on, so its critic bootstraps
  // there (the leader's does not). Without it a follower paid per formed step loses that
  // stream when the leader succeeds, and learns to hold the leader back (timeouts).
  bool followers_bootstrap_at_goal = false;
  CloneObjective clone_objective = CloneObjective::kLikelihood;  // imitation.objective
  double intrinsic_coef = 1.0;             // c in r_ext + c r_int: 1 (paper) / 0.1 (reference)
  uint64_t seed = 0;                       // network init and policy noise
  nn::AdamConfig adam;                     // PyTorch defaults
};

// What one robot's update did (losses before the step).
struct SacStats {
  double critic_loss = 0;    // mean (Q1 - y)^2 + mean (Q2 - y)^2
  double actor_loss = 0;     // E[coef log pi - min Q]
  double alpha_loss = 0;     // -log alpha E[log pi + H-bar]; 0 when entropy_in_reward
  double alpha = 0;          // temperature used in this update (beta when entropy_in_reward)
  double mean_log_prob = 0;  // E[log pi^i(a~ | o^i)] on the batch
  double mean_q = 0;         // E[min(Q1, Q2)(o, a)] on the stored actions
  double clone_loss = 0;     // L_bc on teacher pairs (CloneLoss); 0 without them
  double anchored = 0;       // q_filter: share of the batch the anchor applied to
};

// The behaviour-cloning term of an update: the actor loss becomes
//   E[coef log pi - min Q] + weight * E|min Q| * L_bc
// (TD3+BC's normalisation, so `weight` means the same whatever the critic's scale).
// With actor_frozen (imitation.critic_warmup_episodes) only the critics step: the cloned
// actors and their temperatures stay as they are until the critics have learned what the
// clones' actions are worth, so the first actor steps follow a critic fitted to them rather
// than a random one.
struct CloneTerm {
  const DemoBatch* demo = nullptr;  // null: no term
  double weight = 0.0;
  bool actor_frozen = false;
  // The residual anchor's Q-filter (sac.residual_anchor_q_filter): demo holds the batch's own
  // observations with zero corrections, and a sample is cloned only where
  // min Q(o, a_demo) >= min Q(o, a~).
  bool q_filter = false;
};

}  // namespace cemrrl::learner
