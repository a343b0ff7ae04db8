// Maps a RunConfig (idl/proto/config.proto) to the options of every in-process component:
// the world, the problem sizes, MR-SAC / CEMRRL, the intrinsic reward, the two step-size
// schedules and the loop's ratios (docs/behaviour.md §5). The one place where config fields get meaning.
#pragma once

#include <cstdint>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/demonstrations.h"
#include "cemrrl/learner/dqn.h"
#include "cemrrl/learner/intrinsic.h"
#include "cemrrl/learner/sac_options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/nn/schedule.h"
#include "cemrrl/proto/config.pb.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::learner {

struct TrainOptions {
  sim::WorldModel world;          // MakeScenario(config.scenario), k_nearest from networks
  Dims dims;                      // MLP view (MlpObsDim(K)) or attention view; kJointDim
  bool attention = false;         // CEMRRL_ATT / MR_SAC_ATT / MR_ATT_RL
  bool intrinsic_enabled = true;  // CEMRRL family; MR-SAC, MR-Att-RL: r_int = 0, no intrinsic nets
  // MR_ATT_RL: the actor-critic learner runs MultiRobotDqn on `dqn` instead of SAC on `sac`.
  bool value_based = false;
  SacOptions sac;                 // gamma_step, s, c, alpha init, entropy_in_reward, nets
  DqnOptions dqn;                 // value_based only
  // What the actor's policies run: MakeActorConfig(sac), or MakeQPolicyConfig(dqn).
  nn::ActorConfig actor;
  IntrinsicOptions intrinsic;     // nets, alpha, lambda, beta, terms per ablation
  nn::PolySchedule slow;          // kappa_s + base: actor-critic learning rate
  nn::PolySchedule fast;          // kappa_f + base: intrinsic learning rate
  int64_t warmup_episodes = 10;   // no updates of either learner during these
  int ac_updates_per_episode = 1;
  int ac_batch = 256;
  bool ac_trajectory_uniform = true;  // else transition-uniform
  bool timeouts_terminal = false;     // reference: truncated steps are terminal too
  int64_t ac_replay_capacity = 200000;
  int intrinsic_updates_per_step = 1;
  int intrinsic_steps_per_update = 1;  // rounds at every N-th step of an episode and its last
  int intrinsic_batch = 256;
  int64_t intrinsic_replay_capacity = 200000;
  uint64_t seed = 1;              // run seed (training env seeds start here)
  // Behaviour cloning (ImitationConfig; off at 0) from `teacher`.
  int demo_episodes = 0;
  Teacher teacher;
  int clone_pretrain_updates = 0;
  double clone_weight = 0.0;
  int64_t clone_anneal_episodes = 0;
  int clone_batch = 256;
  int dagger_rounds = 0;     // after the teacher's episodes: rounds where the clones act
  int dagger_episodes = 0;   // per round
  int64_t critic_warmup_episodes = 0;  // RL episodes whose updates leave the actors alone
  bool residual_anchor_q_filter = false;  // sac.residual_anchor_q_filter
  double residual_anchor = 0.0;        // sac.residual_anchor: pull of the residual toward 0
};

// The cloning term's weight for the update after `episodes` ingested episodes.
double CloneWeight(const TrainOptions& options, int64_t episodes);

// Per-step discount: gamma^(dt * v_pref) (TIME_SCALED, paper: 0.99^0.25) or gamma (PER_STEP).
double StepDiscount(const proto::RunConfig& config, const sim::WorldModel& world);

// Builds the options. InvalidArgument naming the field on a bad scenario string, a profile
// that disagrees with the scenario's, an ablation on MR-SAC, or a value out of range.
Result<TrainOptions> MakeTrainOptions(const proto::RunConfig& config);

// Stream ids for DeriveSeed(config.seed, stream): one independent RNG per consumer.
enum SeedStream : uint64_t {
  kSeedPolicyNoise = 1,
  kSeedSac = 2,
  kSeedIntrinsic = 3,
  kSeedAcReplay = 4,
  kSeedIntrinsicReplay = 5,
  kSeedDemoEnv = 6,     // the teacher's episodes
  kSeedDemoSample = 7,  // cloning mini-batches
};

}  // namespace cemrrl::learner
