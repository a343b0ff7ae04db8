#include "cemrrl/idl/validate.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include "cemrrl/base/hash.h"

namespace cemrrl::idl {

const char* RejectCauseName(RejectCause cause) {
  switch (cause) {
    case RejectCause::kRunId: return "run_id";
    case RejectCause::kDims: return "dims";
    case RejectCause::kNonFinite: return "non_finite";
    case RejectCause::kFingerprint: return "fingerprint";
    case RejectCause::kChecksum: return "checksum";
    case RejectCause::kOther: return "other";
  }
  return "unknown";
}

uint64_t RejectCounters::total() const {
  return std::accumulate(by_cause.begin(), by_cause.end(), uint64_t{0});
}

namespace {

using Verdict = std::optional<Rejection>;

Verdict Fail(RejectCause cause, std::string detail) { return Rejection{cause, std::move(detail)}; }

Verdict CheckRun(const std::string& got, const ExpectedLayout& layout) {
  if (got == layout.run_id) return std::nullopt;
  return Fail(RejectCause::kRunId, "run_id '" + got + "', expected '" + layout.run_id + "'");
}

Verdict CheckSize(const std::vector<float>& v, size_t want, const char* field) {
  if (v.size() == want) return std::nullopt;
  return Fail(RejectCause::kDims, std::string(field) + " has " + std::to_string(v.size()) +
                                      " floats, expected " + std::to_string(want));
}

// Exponent bits all ones <=> NaN or Inf; a branch-free OR over the bits vectorises, the
// slow per-element search runs only for a bad vector.
bool AllFinite(const std::vector<float>& v) {
  uint32_t bad = 0;
  for (float x : v) {
    uint32_t bits;
    std::memcpy(&bits, &x, sizeof(bits));
    bad |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return bad == 0;
}

Verdict CheckFinite(const std::vector<float>& v, const char* field) {
  if (AllFinite(v)) return std::nullopt;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      return Fail(RejectCause::kNonFinite, std::string(field) + "[" + std::to_string(i) +
                                               "] = " + std::to_string(v[i]));
    }
  }
  return std::nullopt;
}

// %g: 1e+07 reads better in a log line than to_string's 10000000.000000.
std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", x);
  return buf;
}

// After CheckFinite: a finite reward beyond the bound (kOther: a value out of range).
Verdict CheckRewardBound(const std::vector<float>& v, const char* field) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (std::fabs(v[i]) > kMaxAbsStepReward) {
      return Fail(RejectCause::kOther, std::string(field) + "[" + std::to_string(i) + "] = " +
                                           Num(v[i]) + " beyond the bound |r| <= " +
                                           Num(kMaxAbsStepReward));
    }
  }
  return std::nullopt;
}

// Before anything is keyed by the stream: ids outside the run's range are refused here.
Verdict CheckStream(uint32_t actor_id, uint32_t env_id, const ExpectedLayout& l) {
  if (l.num_actors > 0 && actor_id >= l.num_actors) {
    return Fail(RejectCause::kOther,
                "actor_id " + std::to_string(actor_id) + " out of range 0.." +
                    std::to_string(l.num_actors - 1) +
                    " (distributed.num_actors; a multi-host run sets it for the whole cluster)");
  }
  if (l.envs_per_actor > 0 && env_id >= l.envs_per_actor) {
    return Fail(RejectCause::kOther, "env_id " + std::to_string(env_id) + " of actor " +
                                         std::to_string(actor_id) + " out of range 0.." +
                                         std::to_string(l.envs_per_actor - 1) +
                                         " (distributed.envs_per_actor)");
  }
  return std::nullopt;
}

Verdict CheckEpisodeLength(uint64_t steps, const ExpectedLayout& l, RejectCause cause,
                           const char* what) {
  if (l.max_steps == 0 || steps <= l.max_steps) return std::nullopt;
  return Fail(cause, std::string(what) + " " + std::to_string(steps) +
                         " steps, more than the episode limit of " +
                         std::to_string(l.max_steps) + " (scenario max_steps)");
}

Verdict CheckScalar(float x, const char* field) {
  if (std::isfinite(x)) return std::nullopt;
  return Fail(RejectCause::kNonFinite, std::string(field) + " = " + std::to_string(x));
}

Verdict CheckOutcome(Outcome outcome) {
  if (static_cast<uint8_t>(outcome) <= static_cast<uint8_t>(Outcome::kTimeout)) {
    return std::nullopt;
  }
  return Fail(RejectCause::kOther,
              "outcome " + std::to_string(static_cast<int>(outcome)) + " out of range 0..3");
}

// Every vector of a step: sizes from the layout, then finiteness.
Verdict CheckStep(const StepMsg& s, const ExpectedLayout& l) {
  const size_t robots = l.num_robots;
  const size_t next_obs = s.last() ? robots * l.obs_dim : 0;
  const struct {
    const std::vector<float>* v;
    size_t want;
    const char* name;
  } fields[] = {
      {&s.obs, robots * l.obs_dim, "obs"},
      {&s.joint_obs, l.joint_obs_dim, "joint_obs"},
      {&s.next_joint_obs, l.joint_obs_dim, "next_joint_obs"},
      {&s.action, robots * l.action_dim, "action"},
      {&s.log_prob, robots, "log_prob"},
      {&s.reward_ext, robots, "reward_ext"},
      {&s.next_obs, next_obs, "next_obs"},
  };
  for (const auto& f : fields) {
    if (Verdict v = CheckSize(*f.v, f.want, f.name)) return v;
  }
  for (const auto& f : fields) {
    if (Verdict v = CheckFinite(*f.v, f.name)) return v;
  }
  if (Verdict v = CheckRewardBound(s.reward_ext, "reward_ext")) return v;
  if (l.max_steps > 0 && s.t >= l.max_steps) {
    return Fail(RejectCause::kOther, "t = " + std::to_string(s.t) +
                                         " beyond the episode limit of " +
                                         std::to_string(l.max_steps) + " steps (scenario max_steps)");
  }
  return CheckOutcome(s.outcome);
}

}  // namespace

std::optional<Rejection> Check(const TransitionMsg& msg, const ExpectedLayout& layout) {
  if (Verdict v = CheckRun(msg.run_id, layout)) return v;
  if (Verdict v = CheckStream(msg.actor_id, msg.env_id, layout)) return v;
  return CheckStep(msg.step, layout);
}

std::optional<Rejection> Check(const TrajectoryMsg& msg, const ExpectedLayout& layout) {
  if (Verdict v = CheckRun(msg.run_id, layout)) return v;
  if (Verdict v = CheckStream(msg.actor_id, msg.env_id, layout)) return v;
  if (msg.steps.empty()) return Fail(RejectCause::kDims, "trajectory has no steps");
  if (Verdict v = CheckEpisodeLength(msg.steps.size(), layout, RejectCause::kDims,
                                     "trajectory has")) {
    return v;
  }
  if (Verdict v = CheckSize(msg.r_int, msg.steps.size(), "r_int")) return v;
  for (size_t i = 0; i < msg.steps.size(); ++i) {
    if (Verdict v = CheckStep(msg.steps[i], layout)) {
      v->detail = "steps[" + std::to_string(i) + "]." + v->detail;
      return v;
    }
  }
  if (!std::isfinite(msg.beta)) {
    return Fail(RejectCause::kNonFinite, "beta = " + std::to_string(msg.beta));
  }
  if (Verdict v = CheckFinite(msg.r_int, "r_int")) return v;
  return CheckRewardBound(msg.r_int, "r_int");
}

std::optional<Rejection> Check(const PolicyWeightsMsg& msg, const ExpectedLayout& layout) {
  if (Verdict v = CheckRun(msg.run_id, layout)) return v;
  const std::vector<uint64_t>& known = layout.architectures;
  if (std::find(known.begin(), known.end(), msg.architecture) == known.end()) {
    return Fail(RejectCause::kFingerprint,
                "architecture fingerprint " + std::to_string(msg.architecture) + " unknown");
  }
  if (msg.robot_params.size() != layout.num_robots) {
    return Fail(RejectCause::kDims, "robot_params has " + std::to_string(msg.robot_params.size()) +
                                        " robots, expected " + std::to_string(layout.num_robots));
  }
  for (size_t i = 0; i < msg.robot_params.size() && i < layout.param_counts.size(); ++i) {
    const std::string field = "robot_params[" + std::to_string(i) + "]";
    if (Verdict v = CheckSize(msg.robot_params[i], layout.param_counts[i], field.c_str())) {
      return v;
    }
  }
  const uint64_t sum = WeightsChecksum(msg);
  if (sum != msg.checksum) {
    return Fail(RejectCause::kChecksum, "checksum " + std::to_string(msg.checksum) +
                                            ", computed " + std::to_string(sum));
  }
  // After the checksum: a NaN in correctly summed weights is the sender's training bug.
  for (size_t i = 0; i < msg.robot_params.size(); ++i) {
    const std::string field = "robot_params[" + std::to_string(i) + "]";
    if (Verdict v = CheckFinite(msg.robot_params[i], field.c_str())) return v;
  }
  return std::nullopt;
}

std::optional<Rejection> Check(const EpisodeStatsMsg& msg, const ExpectedLayout& layout) {
  if (Verdict v = CheckRun(msg.run_id, layout)) return v;
  if (Verdict v = CheckStream(msg.actor_id, msg.env_id, layout)) return v;
  if (Verdict v = CheckEpisodeLength(msg.steps, layout, RejectCause::kOther, "episode of")) {
    return v;
  }
  if (Verdict v = CheckScalar(msg.nav_time, "nav_time")) return v;
  if (Verdict v = CheckScalar(msg.afe, "afe")) return v;
  if (Verdict v = CheckScalar(msg.return_ext, "return_ext")) return v;
  if (Verdict v = CheckScalar(msg.return_int, "return_int")) return v;
  return CheckOutcome(msg.outcome);
}

std::optional<Rejection> Check(const StatusMsg& msg, const ExpectedLayout& layout) {
  if (Verdict v = CheckRun(msg.run_id, layout)) return v;
  // Acknowledgements: whole records, each of a stream of this run, at most one per stream,
  // none checkpointing more than it holds.
  if (msg.acked.size() % kAckFields != 0) {
    return Fail(RejectCause::kDims, "acked has " + std::to_string(msg.acked.size()) +
                                        " words, not a multiple of " + std::to_string(kAckFields));
  }
  const uint64_t streams = uint64_t{layout.num_actors} * layout.envs_per_actor;
  if (streams > 0 && msg.acked.size() / kAckFields > streams) {
    return Fail(RejectCause::kDims, "acked names " + std::to_string(msg.acked.size() / kAckFields) +
                                        " streams, the run has " + std::to_string(streams));
  }
  for (size_t i = 0; i < msg.acked.size(); i += kAckFields) {
    if (msg.acked[i] > UINT32_MAX || msg.acked[i + 1] > UINT32_MAX) {
      return Fail(RejectCause::kOther, "acked stream id beyond 32 bits");
    }
    if (Verdict v = CheckStream(static_cast<uint32_t>(msg.acked[i]),
                                static_cast<uint32_t>(msg.acked[i + 1]), layout)) {
      v->detail = "acked: " + v->detail;
      return v;
    }
    if (msg.acked[i + 4] > 0 && msg.acked[i + 4] - 1 > msg.acked[i + 3]) {
      return Fail(RejectCause::kOther, "acked: checkpointed episode beyond the held one");
    }
  }
  if (Verdict v = CheckScalar(msg.steps_per_s, "steps_per_s")) return v;
  if (Verdict v = CheckScalar(msg.wait_s, "wait_s")) return v;
  if (Verdict v = CheckScalar(msg.blocked_s, "blocked_s")) return v;
  return CheckScalar(msg.updates_per_s, "updates_per_s");
}

namespace {

uint64_t Mix(uint64_t h, uint64_t word) { return Fnv1a64Word(h, word); }

uint64_t MixFloats(uint64_t h, const std::vector<float>& v) {
  const size_t pairs = v.size() / 2;
  for (size_t i = 0; i < pairs; ++i) {
    uint64_t word;
    std::memcpy(&word, v.data() + 2 * i, sizeof(word));
    h = Mix(h, word);
  }
  if (v.size() % 2 != 0) {
    uint32_t last;
    std::memcpy(&last, v.data() + v.size() - 1, sizeof(last));
    h = Mix(h, last);
  }
  return h;
}

}  // namespace

uint64_t WeightsChecksum(const PolicyWeightsMsg& msg) {
  uint64_t h = Mix(Mix(kFnv1aOffset, msg.version), msg.architecture);
  h = Mix(h, msg.robot_params.size());
  for (const std::vector<float>& p : msg.robot_params) h = MixFloats(Mix(h, p.size()), p);
  return h;
}

void Validator::Reject(const Rejection& rejection) {
  const auto index = static_cast<size_t>(rejection.cause);
  ++counters_.by_cause[index];
  if (logged_[index]) return;
  logged_[index] = true;
  spdlog::warn("dropping received sample ({}): {} (further '{}' drops are only counted)",
               RejectCauseName(rejection.cause), rejection.detail,
               RejectCauseName(rejection.cause));
}

}  // namespace cemrrl::idl
