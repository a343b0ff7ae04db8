// Algorithm 1 in one process, one thread, by direct calls (docs/architecture.md §2): the rollout
// actor steps its env, the intrinsic learner ingests every step (scoring r_int, fast
// updates), the scored episode goes to the actor-critic learner (slow updates), and its new
// weights reach the actor for the next episode. Seeded from config.seed: the same config
// gives the same episode returns bit for bit. The reference semantics of the distributed run.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "cemrrl/actor/rollout_actor.h"
#include "cemrrl/base/result.h"
#include "cemrrl/learner/ac_learner.h"
#include "cemrrl/learner/episode_report.h"
#include "cemrrl/learner/intrinsic_learner.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::run {

// Totals the checkpoint must restore besides networks and RNGs.
struct TrainerCounters {
  int64_t episodes = 0;  // completed episodes
  int64_t env_steps = 0;
};

class InProcessTrainer {
 public:
  // Maps and validates the config (InvalidArgument naming the field) and builds everything.
  static Result<std::unique_ptr<InProcessTrainer>> Create(const proto::RunConfig& config);
  explicit InProcessTrainer(const learner::TrainOptions& options);

  using EpisodeCallback = std::function<void(const learner::EpisodeReport&)>;
  // Runs `episodes` more episodes (or until RequestStop), calling on_episode after each.
  // Returns the number of episodes run. Stops only at episode boundaries.
  int64_t Run(int64_t episodes, const EpisodeCallback& on_episode = {});
  // Thread- and signal-safe: the current Run (and any later one, until ClearStop) returns
  // after the episode in progress.
  void RequestStop() { stop_.store(true); }
  void ClearStop() { stop_.store(false); }
  bool stop_requested() const { return stop_.load(); }
  // The actor-critic learner's divergence check: Run stops at the first non-finite update.
  const Status& health() const { return ac_.health(); }

  const learner::TrainOptions& options() const { return options_; }
  const TrainerCounters& counters() const { return counters_; }

  // Checkpoint access. Networks + Adam: ac().VisitNetworks and, if intrinsic().reward(), its
  // VisitState + log_beta()/beta_adam(); replays + warm-up progress via the learners'
  // mutable_replay()/set_warmup_progress(); RNGs and counters below.
  learner::ActorCriticLearner& ac() { return ac_; }
  learner::IntrinsicLearner& intrinsic() { return intrinsic_; }
  actor::RolloutActor& rollout() { return actor_; }
  // Every RNG by a stable name: "env<k>", "policy_noise<k>", "sac" (not MR-Att-RL),
  // "ac_replay", "intrinsic_replay". Restoring = overwrite via Rng::restore in the callback.
  void VisitRngs(const std::function<void(const std::string& name, Rng* rng)>& visit);
  // Every counter by name ("episodes", "env_steps", "ac_updates", "ac_episodes",
  // "ac_transitions", "intrinsic_steps", "intrinsic_updates", "intrinsic_episodes",
  // "next_episode<k>"); restoring = overwrite *value in the callback.
  void VisitCounters(const std::function<void(const std::string& name, int64_t* value)>& visit);
  // After restoring: re-publishes the learner's weights to the actor and makes every env
  // start a fresh episode from its restored RNG.
  Status AfterRestore();

 private:
  learner::EpisodeReport RunEpisode();

  learner::TrainOptions options_;
  actor::RolloutActor actor_;
  learner::IntrinsicLearner intrinsic_;
  learner::ActorCriticLearner ac_;
  TrainerCounters counters_;
  std::atomic<bool> stop_{false};
  nn::Step step_;
  learner::ScoredEpisode scored_;
};

// The actor options the trainer uses for a TrainOptions (1 env, stochastic, training seeds).
actor::ActorOptions MakeActorOptions(const learner::TrainOptions& options);

}  // namespace cemrrl::run
