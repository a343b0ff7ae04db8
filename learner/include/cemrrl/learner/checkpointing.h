// Checkpoints of a training run (idl/proto/checkpoint.proto): every network, optimizer
// moments and step, SAC temperatures, log beta, every RNG and counter, and the config.
// Decoupled from the trainer type (cemrrl_learner does not depend on actor/): the trainer
// is seen through TrainerViews; ViewsOf(trainer) builds them for InProcessTrainer.
// With train.checkpoint_replay (default) both learners' replays and warm-up progress are
// saved too, so a resumed run continues bit for bit; without, a resumed run re-warms.
#pragma once

#include <functional>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/learner/ac_learner.h"
#include "cemrrl/learner/intrinsic_learner.h"
#include "cemrrl/nn/experience.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/proto/checkpoint.pb.h"

namespace cemrrl::learner {

using RngVisitor = std::function<void(const std::string& name, Rng* rng)>;
using CounterVisitor = std::function<void(const std::string& name, int64_t* value)>;

// Everything a checkpoint captures, by reference into a live trainer. A learner process
// running one role leaves the other learner null: only that part is captured / restored.
struct TrainerViews {
  ActorCriticLearner* ac = nullptr;
  IntrinsicLearner* intrinsic = nullptr;
  std::function<void(const RngVisitor&)> visit_rngs;
  std::function<void(const CounterVisitor&)> visit_counters;
  std::string role = "inproc";  // Checkpoint.role: "inproc", "both", "intrinsic", "actor_critic"
};

// Views of any trainer with ac(), intrinsic(), VisitRngs(), VisitCounters().
template <typename Trainer>
TrainerViews ViewsOf(Trainer& t) {
  return {&t.ac(), &t.intrinsic(),
          [&t](const RngVisitor& v) { t.VisitRngs(v); },
          [&t](const CounterVisitor& v) { t.VisitCounters(v); }, "inproc"};
}

// The whole state as a Checkpoint (role views.role, created_unix_ms now); replays included
// iff config.train().checkpoint_replay().
proto::Checkpoint CaptureCheckpoint(const TrainerViews& views, const proto::RunConfig& config);

// Overwrites the trainer's state. The trainer must have been built from a config with the
// same architecture: a missing block, a size or fingerprint mismatch -> FailedPrecondition
// naming the block; a malformed replay snapshot -> DataLoss naming the replay; everything is
// checked before anything is written. A checkpoint without replays restores with warm-up
// progress 0 (logged warning). The caller then calls the trainer's AfterRestore().
Status RestoreCheckpoint(const proto::Checkpoint& checkpoint, const TrainerViews& views);

// The actor-critic learner's per-stream marks the checkpoint holds (empty: none).
ActorCriticLearner::StreamMarks StreamMarksFromCheckpoint(const proto::Checkpoint& checkpoint);

// The three actors' weights ("robot<i>.actor") for policies of `config`; version = the
// checkpoint's ac_updates. FailedPrecondition on a missing block or a fingerprint mismatch.
Result<nn::PolicyWeights> PolicyWeightsFromCheckpoint(const proto::Checkpoint& checkpoint,
                                                      const nn::ActorConfig& config);

// Counter `name` as saved (Scalar "counter/<name>"), or -1 when absent.
int64_t CheckpointCounter(const proto::Checkpoint& checkpoint, const std::string& name);

}  // namespace cemrrl::learner
