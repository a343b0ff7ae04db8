// Conversions between the components' plain records (nn::Step, nn::StepInfo,
// nn::PolicyWeights; docs/architecture.md §2) and the DDS messages (messages.h), in exactly
// one place (docs/architecture.md §4). Every float is copied bit for bit, so a lock-step
// distributed run sees the same numbers as the in-process trainer; EpisodeStats narrows
// doubles to float here and only here, and the in-process path calls the same function to
// compare exactly.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/nn/experience.h"

namespace cemrrl::idl {

// One env step as the actor publishes it. next_obs is sent only on the last step (see
// messages.h); `outcome` is the episode's outcome on the last step, kRunning otherwise.
// Reuses out's buffers.
void ToTransitionMsg(const std::string& run_id, const nn::StepInfo& info, const nn::Step& step,
                     Outcome outcome, TransitionMsg* out);

// Where a transition came from (actor, env, episode, t, policy version).
nn::StepInfo InfoOf(const TransitionMsg& msg);

// The step part of a (validated) message; next_obs is copied when present (last step) and
// left as is otherwise, next_joint always; r_int = 0. Reuses out's buffers.
void FromStepMsg(const StepMsg& msg, nn::Step* out);

// Inside an episode o'_t is o_{t+1} (the sim draws perceptions once per state): completes
// (*steps)[i].next_obs from (*steps)[i+1].obs for every step but the last.
void FillNextObs(std::vector<nn::Step>* steps);

// A scored episode for the trajectory topic: first names the stream, r_int from the steps,
// beta and the intrinsic learner's update count. Reuses out's buffers.
void ToTrajectoryMsg(const std::string& run_id, const nn::StepInfo& first,
                     std::span<const nn::Step> steps, double beta, uint64_t intrinsic_version,
                     TrajectoryMsg* out);

// Back from a (validated) trajectory: steps with r_int and next_obs (FillNextObs) and the
// stream of step 0. InvalidArgument if the step indices are not 0, 1, ..., n-1 or a step
// before the last ends the episode.
Status FromTrajectoryMsg(const TrajectoryMsg& msg, nn::StepInfo* first,
                         std::vector<nn::Step>* steps);

// Weights with checksum = WeightsChecksum(msg), and back (a validated message).
PolicyWeightsMsg ToWeightsMsg(const std::string& run_id, const nn::PolicyWeights& weights);
nn::PolicyWeights FromWeightsMsg(const PolicyWeightsMsg& msg);

// What an actor reports per episode, in the simulator's double precision.
struct EpisodeSummary {
  uint32_t actor = 0, env = 0;
  uint64_t episode = 0;
  Outcome outcome = Outcome::kRunning;
  uint32_t steps = 0;
  double nav_time = 0.0, afe = 0.0;           // s, m
  std::array<double, nn::kRobots> ext_return{};  // undiscounted, per robot
  double int_return = 0.0;                    // 0 when unknown (actors)
  uint64_t policy_version = 0;
};

// return_ext = (sum over robots of ext_return) / kRobots, i.e. the sum over steps of the
// robot-mean r_ext, computed in double and rounded to float once.
EpisodeStatsMsg ToEpisodeStatsMsg(const std::string& run_id, const EpisodeSummary& summary);

}  // namespace cemrrl::idl
