// The rollout actor (docs/architecture.md §1–2): "a thing that turns weights and seeds into
// transitions". It owns K environments and, per env, the three decentralised policies
// (robot i's policy sees only o^i), steps them with stochastic (training) or deterministic
// (evaluation) actions and emits one plain nn::Step per env step. It knows nothing about
// learners or transports: the in-process trainer and the DDS actor process drive it alike.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/nn/experience.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/env.h"

namespace cemrrl::actor {

struct ActorOptions {
  sim::WorldModel model;
  nn::ActorConfig policy;      // the learner's actor configuration (fingerprint must match)
  bool attention_view = false; // observation: attention view (-Att) or MLP view
  int num_envs = 1;            // K
  int actor_id = 0;            // StepInfo::actor
  uint64_t env_seed = 0;       // env k seeded env_seed + k (EnvPool)
  uint64_t noise_seed = 0;     // env k's policy-noise Rng seeded DeriveSeed(noise_seed, k)
  bool deterministic = false;  // evaluation: a = tanh(mu)
  bool swap_at_step = false;   // weights swap before any step instead of at episode starts
};

// What an episode did (the EpisodeStats topic's content).
struct EpisodeStats {
  int actor = 0;
  int env = 0;
  uint64_t episode = 0;
  int64_t policy_version = 0;  // version used at the episode's first step
  sim::EpisodeMetrics metrics; // outcome, steps, nav time, AFE, per-robot ext returns
};

class RolloutActor {
 public:
  // Builds the envs (each starts its first episode) and 3 policies per env, initialised
  // from DeriveSeed(noise_seed, 1000 + robot) (normally replaced by SetWeights first).
  explicit RolloutActor(ActorOptions options);

  const ActorOptions& options() const { return options_; }
  int num_envs() const { return static_cast<int>(envs_.size()); }
  int obs_dim() const;    // per robot
  int joint_dim() const;  // sim::kJointDim

  // Stages new weights (copied). They take effect at each env's next episode start (or
  // next step with swap_at_step); versions older than the staged ones are ignored unless
  // `allow_older` (a new learner instance counting from 0 again: every env then swaps).
  // FailedPrecondition on a fingerprint mismatch, InvalidArgument on a size mismatch.
  Status SetWeights(const nn::PolicyWeights& weights, bool allow_older = false);
  // Newest staged version and the one env k is acting with.
  int64_t staged_version() const { return staged_ ? staged_->version : -1; }
  int64_t env_version(int env) const { return slots_.at(env).version; }

  // Steps env k once: *step gets obs, joint obs, actions, behaviour log-probs, extrinsic
  // rewards, flags and next observations; *info where it came from. Returns true when the
  // episode ended with this step; then *ended is filled and the env starts its next
  // episode lazily, at its next StepEnv (so RNG states saved in between resume exactly).
  bool StepEnv(int env, nn::Step* step, nn::StepInfo* info, EpisodeStats* ended);

  // RNGs of env k (simulator: starts + noise) and of its policy noise (checkpoints).
  Rng& env_rng(int env) { return envs_.at(env)->rng(); }
  Rng& noise_rng(int env) { return slots_.at(env).noise; }
  // Episodes env k has started (its next episode id, per stream); restore sets it.
  uint64_t next_episode(int env) const { return slots_.at(env).next_episode; }
  void set_next_episode(int env, uint64_t id) { slots_.at(env).next_episode = id; }
  // After a restore: every env starts a fresh episode at its next step (from its current,
  // restored RNG) and the staged weights are forgotten, so the next SetWeights always loads.
  void RestartAll();
  const sim::Env& env(int k) const { return *envs_.at(k); }

 private:
  struct Slot {
    std::array<std::unique_ptr<nn::Policy>, nn::kRobots> policies;
    Rng noise;
    int64_t version = -1;  // -1: initial (unpublished) weights
    uint64_t next_episode = 0;
    uint64_t episode = 0;
    int t = 0;
    bool needs_reset = false;
    bool in_episode = false;
    int64_t first_version = 0;
    bool force_swap = false;  // older weights staged (SetWeights allow_older)
  };
  void BeginEpisode(int env);
  void MaybeSwap(int env);
  void Observe(int env, std::vector<float>* obs, std::vector<float>* joint) const;

  ActorOptions options_;
  std::vector<std::unique_ptr<sim::Env>> envs_;
  std::vector<Slot> slots_;
  std::shared_ptr<const nn::PolicyWeights> staged_;
  std::vector<float> obs_scratch_;
  std::array<float, nn::kActionDim> act_scratch_{};
};

}  // namespace cemrrl::actor
