// The actor process's DDS endpoints (private to cemrrl_actor_process).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "cemrrl/actor/actor_process.h"
#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/validate.h"
#include "cemrrl/nn/experience.h"

namespace cemrrl::actor {

struct ActorTransport {
  // Endpoints on options.run_id; weights validated against the policy layout.
  static Result<ActorTransport> Create(const ActorProcessOptions& options, int obs_dim,
                                       int joint_dim, uint64_t fingerprint, size_t params);

  // Takes every pending weights message (waiting up to `timeout` for the first); returns
  // the newest valid one in *out (version > *have) and true, else false.
  Result<bool> PollWeights(std::chrono::milliseconds timeout, int64_t have,
                           nn::PolicyWeights* out);
  // Newest policy version any actor-critic learner reported on cemrrl/status (or -1).
  int64_t PollLearnerVersion();
  // Writes, retrying while the reliable writer is blocked by a full reader (back-pressure
  // from a faithful learner) until `stop`; *stalls counts the retries.
  Status WriteTransition(const idl::TransitionMsg& msg, const std::atomic<bool>& stop,
                         int64_t* stalls);

  idl::Participant participant;
  idl::Topic<idl::TransitionMsg> transition_topic;
  idl::Topic<idl::PolicyWeightsMsg> weights_topic;
  idl::Topic<idl::EpisodeStatsMsg> stats_topic;
  idl::Topic<idl::StatusMsg> status_topic;
  idl::Writer<idl::TransitionMsg> transitions;
  idl::Writer<idl::EpisodeStatsMsg> stats;
  idl::Writer<idl::StatusMsg> status;
  idl::Reader<idl::PolicyWeightsMsg> weights;
  idl::Reader<idl::StatusMsg> learner_status;
  idl::Validator validator;
  std::vector<idl::PolicyWeightsMsg> weights_batch;
  std::vector<idl::StatusMsg> status_batch;
  int64_t learner_version = -1;
};

}  // namespace cemrrl::actor
