// Checkpoints of the distributed learner processes (`cemrrl learner --role ...`): the part
// of the role(s) a process runs, in the in-process trainer's Checkpoint format
// (checkpointing.h) with role "both", "intrinsic" or "actor_critic"; the other part's
// blocks are absent. Restore goes through RestoreCheckpoint, so the checks are the same.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/learner/ac_learner.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/intrinsic_learner.h"
#include "cemrrl/proto/checkpoint.pb.h"

namespace cemrrl::learner {

// Views of a learner process's live learners; a null one is a role this process does not
// run. Counters: "episodes" (the actor-critic's, else the intrinsic's), "ac_updates" (the
// policy version and step-size position e), "ac_*", "intrinsic_*"; RNGs "sac",
// "ac_replay", "intrinsic_replay".
TrainerViews LearnerViews(ActorCriticLearner* ac, IntrinsicLearner* intrinsic);

// The parts a checkpoint holds, from its role ("inproc" and "both" hold both).
bool HasIntrinsicPart(const proto::Checkpoint& checkpoint);
bool HasActorCriticPart(const proto::Checkpoint& checkpoint);

// The state of the non-null learners (at least one), role from which are non-null.
proto::Checkpoint CaptureLearnerCheckpoint(ActorCriticLearner* ac, IntrinsicLearner* intrinsic,
                                           const proto::RunConfig& config);

// Restores the non-null learners. FailedPrecondition when the checkpoint lacks a needed
// part (naming its role) and RestoreCheckpoint's errors otherwise; nothing written then.
Status RestoreLearnerCheckpoint(const proto::Checkpoint& checkpoint, ActorCriticLearner* ac,
                                IntrinsicLearner* intrinsic);

// Adds `part`'s blocks, RNGs, counters and replays that `into` lacks; role becomes "both"
// when the two together hold both parts. Names are disjoint except "counter/episodes".
void MergeCheckpointPart(const proto::Checkpoint& part, proto::Checkpoint* into);

// File names in a checkpoint folder: "learner" (both), "learner-intrinsic", "learner-ac".
std::string CheckpointPrefix(bool intrinsic, bool actor_critic);

// Writes <dir>/<prefix>-<episodes>.ckpt atomically, makes <prefix>-latest.ckpt the same
// file (hard link renamed in; full write as fallback) and keeps the newest `keep` numbered
// files of that prefix (0 = all). Internal on I/O failure, naming the file.
Status WriteLearnerCheckpoint(const std::string& dir, const std::string& prefix,
                              int64_t episodes, const proto::Checkpoint& checkpoint, int keep);

// `path` itself if it is a file; for a folder (a checkpoints folder, or a run folder with
// checkpoints/ inside) the newest *-latest.ckpt / latest.ckpt that holds the wanted parts.
// NotFound naming `path` when there is none.
Result<std::string> FindLearnerCheckpoint(const std::string& path, bool intrinsic,
                                          bool actor_critic);

// Periodic checkpoints of a learner process, every `every` episodes of the driving learner
// (the actor-critic's if run, else the intrinsic's). Each role calls its On* from its own
// thread between updates; with both roles the actor-critic part is taken when due, the
// intrinsic part at that role's next call, and the merged checkpoint is written then.
class PeriodicCheckpointer {
 public:
  PeriodicCheckpointer(proto::RunConfig config, std::string dir, int64_t every, bool intrinsic,
                       bool actor_critic, int keep);
  void OnActorCritic(ActorCriticLearner* ac);
  void OnIntrinsic(IntrinsicLearner* intrinsic);
  int64_t written() const;  // checkpoints written so far
  // The actor-critic part's stream marks in the newest checkpoint written (nullopt: none
  // yet, or this process runs no actor-critic part).
  std::optional<ActorCriticLearner::StreamMarks> written_marks() const;
  // The first periodic write that failed (kDataLoss, naming the file), else OK: the
  // process must stop, as its crash-recovery window would grow without a bound.
  Status status() const;

 private:
  bool Due(int64_t episodes);  // needs mu_
  void Write(const proto::Checkpoint& ck, int64_t episodes);  // needs mu_, takes results_mu_

  const proto::RunConfig config_;
  const std::string dir_, prefix_;
  const int64_t every_;
  const bool intrinsic_, actor_critic_;
  const int keep_;
  // mu_ is held through a write (seconds on a slow disk). The actor-critic thread only
  // try-locks it, and reads what was written under results_mu_, which is never held
  // across file I/O: its status, which the actors and the launcher's drain take for a
  // sign of life, must not wait for the intrinsic thread's fsync.
  std::mutex mu_;
  int64_t next_at_ = -1;  // -1: set at the first call (after a restore)
  bool pending_ = false;  // actor-critic part taken, waiting for the intrinsic one
  int64_t pending_episodes_ = 0;
  proto::Checkpoint pending_ck_;
  mutable std::mutex results_mu_;
  int64_t written_ = 0;
  std::optional<ActorCriticLearner::StreamMarks> written_marks_;
  Status status_;
  std::atomic<bool> failed_{false};
};

}  // namespace cemrrl::learner
