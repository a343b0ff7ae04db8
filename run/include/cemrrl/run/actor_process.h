// The actor process loop over DDS (`cemrrl actor`): a RolloutActor whose weights come from
// cemrrl/policy_weights and whose steps go to cemrrl/transition (one sample per env step)
// and cemrrl/episode_stats (one per episode). The RolloutActor itself is the same object
// the in-process trainer drives; only the transport lives here (docs/architecture.md §2).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "cemrrl/actor/rollout_actor.h"
#include "cemrrl/base/result.h"
#include "cemrrl/idl/security.h"

namespace cemrrl::run {

struct ActorProcessOptions {
  actor::ActorOptions actor;           // K envs, seeds, policy layout (the learner's)
  std::string run_id;           // DDS partition and the run id of every message
  uint32_t domain_id = 0;
  std::string dds_config;       // participant.h ParticipantOptions::config
  idl::SecurityOptions security;  // identity "actor"; off when security.dir is empty
  int64_t episodes = 0;         // this actor's episode budget; 0 = until stopped
  // An episode starts only when staged >= learner newest - lag and at most
  // max(1, lag / ac_updates_per_episode) episodes of all actors await the learner.
  int64_t max_policy_lag = 2;
  // Throughput mode: learners drop what they cannot learn from, so only the weights part
  // of the bound applies (dropped episodes would never leave "in flight").
  bool throughput = false;
  // Lock-step (1 actor, 1 env): before episode n+1, wait for LockstepVersion(n+1, ...).
  bool lockstep = false;
  int64_t warmup_episodes = 10;
  int ac_updates_per_episode = 1;
  int32_t transition_depth = 0;  // writer keep-all limit; 0 = topic default
  // Finished episodes per env kept until the learner acknowledges them, and resent to a
  // learner that comes back (actor_transport.h); a full window holds the env. 0: off.
  int32_t resend_window = 0;
  // A launcher's monitor (its participant's GUID, idl::Participant::Guid): the first episode
  // waits until that monitor's EpisodeStats reader matched (up to 20 s), not just
  // any reader. Empty: any one, for up to 2 s.
  std::string monitor_participant;
  double status_period_s = 1.0;  // cemrrl/status
  double log_period_s = 5.0;     // spdlog progress line
};

// The weights version a faithful actor-critic learner holds after ingesting `episodes`
// episodes: max(0, episodes - warmup) * updates_per_episode (ActorCriticLearner's warm-up).
int64_t LockstepVersion(int64_t episodes, int64_t warmup, int updates_per_episode);

struct ActorProcessCounters {
  int64_t steps = 0, episodes = 0;
  int64_t backpressure_stalls = 0;  // transition writes that blocked max_blocking and retried
  int64_t weight_updates = 0;       // accepted weight messages
  int64_t max_lag_seen = 0;         // newest known - version acted with, at episode starts
  int64_t inflight_waits = 0;       // 20 ms waits for the learner to catch up (max_policy_lag)
  double window_wait_s = 0;         // seconds held by a full resend window
};

class ActorProcess {
 public:
  // Opens the participant, topics and endpoints. Errors: transport setup (kInternal /
  // kInvalidArgument naming the endpoint), lockstep with more than one env.
  static Result<std::unique_ptr<ActorProcess>> Create(const ActorProcessOptions& options);
  ~ActorProcess();

  // Waits for a learner (first weights, a transition reader), then steps the envs round
  // robin until `stop` or the episode budget is spent. Returns OK on either; an error only
  // if the transport fails. Thread: the caller's; `stop` may be set from a signal handler.
  Status Run(const std::atomic<bool>& stop);

  const ActorProcessCounters& counters() const;

 private:
  struct Impl;
  explicit ActorProcess(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cemrrl::run
