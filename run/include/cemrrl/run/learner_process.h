// The learner processes over DDS (`cemrrl learner --role ...`). The intrinsic role turns
// cemrrl/transition samples into scored cemrrl/trajectory episodes with the same
// IntrinsicLearner the in-process trainer calls; the actor-critic role turns trajectories
// into cemrrl/policy_weights with the same ActorCriticLearner. Only the transport differs
// (docs/architecture.md §2); the DDS glue around cemrrl_learner.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/security.h"
#include "cemrrl/learner/ac_learner.h"
#include "cemrrl/learner/intrinsic_learner.h"
#include "cemrrl/learner/options.h"

namespace cemrrl::run {

enum class LearnerRole { kIntrinsic, kActorCritic, kBoth };

// "intrinsic", "actor-critic" or "both"; InvalidArgument naming the value otherwise.
Result<LearnerRole> ParseLearnerRole(std::string_view text);

struct LearnerProcessOptions {
  learner::TrainOptions train;
  LearnerRole role = LearnerRole::kBoth;
  std::string run_id;           // DDS partition and the expected run id of every sample
  uint32_t domain_id = 0;
  std::string dds_config;       // participant.h ParticipantOptions::config
  idl::SecurityOptions security;  // identity "learner"; off when security.dir is empty
  // Random per process (RunLearnerProcess draws it when 0): in its Status and weights, so
  // actors follow one learner instance at a time.
  uint64_t instance = 0;
  // Before publishing anything, listen this long on cemrrl/status for a live learner of the
  // same run and role(s) and refuse to start if one is there (0: no check). Ends after
  // `guard_quiet` when no Status writer of the run has been discovered by then. Longer than
  // the actors' grace for a silent learner (ActorTransport::kLearnerDeadAfterS, 3 s): when a
  // replacement publishes its first weights the actors already count its predecessor dead,
  // so they take them at once (a restart from scratch starts again from v0).
  std::chrono::milliseconds guard_window{3500};
  std::chrono::milliseconds guard_quiet{1000};
  // Faithful (false): a learner that is behind stops taking samples, its reader's keep-all
  // limits fill and the reliable writers upstream block. Throughput (true): it takes
  // everything and drops whole episodes beyond `backlog_episodes`, reporting the ratio.
  bool throughput = false;
  size_t backlog_episodes = 4;
  int32_t transition_depth = 0;  // reader keep-all limits; 0 = topic default
  int32_t trajectory_depth = 0;
  // The actors' resend window (distributed.resend_window_episodes): the actor-critic role
  // publishes its acknowledgements (status) at least every quarter window of ingested
  // episodes, so a window never fills while the learner keeps up.
  int32_t resend_window = 0;
  int64_t episodes = 0;          // each role stops after ingesting this many; 0 = never
  // The actor-critic role appends a metrics row (cemrrl/learner/metrics_csv.h) per ingested
  // episode here: its losses, temperatures and the intrinsic learner's r_int terms, which
  // the actors never see. "" = none.
  std::string metrics_path;
  double status_period_s = 1.0;  // cemrrl/status
  double log_period_s = 5.0;     // spdlog progress line
  // Called once on the way out with the live learners (null for a role not run), e.g. to
  // write a checkpoint on SIGTERM, and whether actors still write transitions to us (a stop
  // mid-run rather than at its end). May be empty.
  std::function<void(learner::ActorCriticLearner*, learner::IntrinsicLearner*, bool actors_writing)> on_exit;
  // Called once the learners exist, before any sample is taken (--resume restores here);
  // an error ends the process before it runs. Counters reported on cemrrl/status (episodes
  // ingested) then count from this point. May be empty.
  std::function<Status(learner::ActorCriticLearner*, learner::IntrinsicLearner*)> on_start;
  // Called by each role from its own thread between two ingestions with its own learner
  // (the other null), e.g. for periodic checkpoints. May be empty.
  std::function<void(learner::ActorCriticLearner*, learner::IntrinsicLearner*)> at_safe_point;
  // The actor-critic part's stream marks in the newest checkpoint this process wrote
  // (nullopt: none yet, so what it started from, restored or empty, is what a crash keeps).
  // The actors keep what it does not hold, to resend after a crash. Empty function: no
  // periodic checkpoints, so acknowledge what is held (a crash restarts from nothing).
  std::function<std::optional<learner::ActorCriticLearner::StreamMarks>()> checkpointed_marks;
};

// Runs the role(s) until `stop` (may be set by a signal handler) or the episode budget;
// kBoth runs the intrinsic role on a second thread, the trajectory still over DDS.
// Returns OK on a clean stop; errors only for transport failures.
Status RunLearnerProcess(const LearnerProcessOptions& options, const std::atomic<bool>& stop);

}  // namespace cemrrl::run
