#include "cemrrl/idl/bridge.h"

#include <numeric>

#include "cemrrl/idl/validate.h"

namespace cemrrl::idl {
namespace {

template <size_t N>
void AssignArray(const std::array<float, N>& a, std::vector<float>* out) {
  out->assign(a.begin(), a.end());
}

template <size_t N>
void CopyToArray(const std::vector<float>& v, std::array<float, N>* out) {
  // Sizes were checked by the Validator; a short vector leaves the tail untouched.
  const size_t n = std::min(v.size(), N);
  std::copy(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), out->begin());
}

// A last step's outcome from its flags (precedence collision > success > timeout).
Outcome OutcomeOf(const nn::Step& s) {
  if (s.success) return Outcome::kSuccess;
  if (s.terminated) return Outcome::kCollision;
  return s.truncated ? Outcome::kTimeout : Outcome::kRunning;
}

void ToStepMsg(const nn::StepInfo& info, const nn::Step& step, Outcome outcome, StepMsg* m) {
  m->t = static_cast<uint32_t>(info.t);
  m->policy_version = static_cast<uint64_t>(info.policy_version);
  m->obs.assign(step.obs.begin(), step.obs.end());
  m->joint_obs.assign(step.joint.begin(), step.joint.end());
  m->next_joint_obs.assign(step.next_joint.begin(), step.next_joint.end());
  AssignArray(step.action, &m->action);
  AssignArray(step.log_prob, &m->log_prob);
  AssignArray(step.reward, &m->reward_ext);
  m->terminated = step.terminated;
  m->truncated = step.truncated;
  const bool last = step.terminated || step.truncated;
  m->outcome = last ? outcome : Outcome::kRunning;
  if (last) {
    m->next_obs.assign(step.next_obs.begin(), step.next_obs.end());
  } else {
    m->next_obs.clear();
  }
}

}  // namespace

void ToTransitionMsg(const std::string& run_id, const nn::StepInfo& info, const nn::Step& step,
                     Outcome outcome, TransitionMsg* out) {
  out->run_id = run_id;
  out->actor_id = static_cast<uint32_t>(info.actor);
  out->env_id = static_cast<uint32_t>(info.env);
  out->episode_id = info.episode;
  ToStepMsg(info, step, outcome, &out->step);
}

nn::StepInfo InfoOf(const TransitionMsg& msg) {
  nn::StepInfo info;
  info.actor = static_cast<int>(msg.actor_id);
  info.env = static_cast<int>(msg.env_id);
  info.episode = msg.episode_id;
  info.t = static_cast<int>(msg.step.t);
  info.policy_version = static_cast<int64_t>(msg.step.policy_version);
  return info;
}

void FromStepMsg(const StepMsg& m, nn::Step* out) {
  out->obs.assign(m.obs.begin(), m.obs.end());
  out->joint.assign(m.joint_obs.begin(), m.joint_obs.end());
  out->next_joint.assign(m.next_joint_obs.begin(), m.next_joint_obs.end());
  CopyToArray(m.action, &out->action);
  CopyToArray(m.log_prob, &out->log_prob);
  CopyToArray(m.reward_ext, &out->reward);
  out->r_int = 0.0f;
  out->terminated = m.terminated;
  out->success = m.terminated && m.outcome == Outcome::kSuccess;
  out->truncated = m.truncated;
  if (!m.next_obs.empty()) out->next_obs.assign(m.next_obs.begin(), m.next_obs.end());
}

void FillNextObs(std::vector<nn::Step>* steps) {
  for (size_t i = 0; i + 1 < steps->size(); ++i) {
    (*steps)[i].next_obs.assign((*steps)[i + 1].obs.begin(), (*steps)[i + 1].obs.end());
  }
}

void ToTrajectoryMsg(const std::string& run_id, const nn::StepInfo& first,
                     std::span<const nn::Step> steps, double beta, uint64_t intrinsic_version,
                     TrajectoryMsg* out) {
  out->run_id = run_id;
  out->actor_id = static_cast<uint32_t>(first.actor);
  out->env_id = static_cast<uint32_t>(first.env);
  out->episode_id = first.episode;
  out->intrinsic_version = intrinsic_version;
  out->beta = beta;
  out->steps.resize(steps.size());
  out->r_int.resize(steps.size());
  nn::StepInfo info = first;
  for (size_t i = 0; i < steps.size(); ++i) {
    // Every step keeps the version that chose its action; ScoredEpisode::first only has
    // step 0's, so later steps carry it too (a swap happens only at episode starts).
    info.t = static_cast<int>(i);
    ToStepMsg(info, steps[i], OutcomeOf(steps[i]), &out->steps[i]);
    out->r_int[i] = steps[i].r_int;
  }
}

Status FromTrajectoryMsg(const TrajectoryMsg& msg, nn::StepInfo* first,
                         std::vector<nn::Step>* steps) {
  const size_t n = msg.steps.size();
  for (size_t i = 0; i < n; ++i) {
    const StepMsg& s = msg.steps[i];
    if (s.t != i) {
      return InvalidArgument("trajectory of episode " + std::to_string(msg.episode_id) +
                             ": steps[" + std::to_string(i) + "].t = " + std::to_string(s.t));
    }
    if (s.last() != (i + 1 == n)) {
      return InvalidArgument("trajectory of episode " + std::to_string(msg.episode_id) +
                             ": steps[" + std::to_string(i) + "] of " + std::to_string(n) +
                             (s.last() ? " ends the episode early" : " is last but not done"));
    }
  }
  steps->resize(n);
  for (size_t i = 0; i < n; ++i) {
    FromStepMsg(msg.steps[i], &(*steps)[i]);
    (*steps)[i].r_int = msg.r_int[i];
  }
  FillNextObs(steps);
  first->actor = static_cast<int>(msg.actor_id);
  first->env = static_cast<int>(msg.env_id);
  first->episode = msg.episode_id;
  first->t = 0;
  first->policy_version = n > 0 ? static_cast<int64_t>(msg.steps[0].policy_version) : 0;
  return OkStatus();
}

PolicyWeightsMsg ToWeightsMsg(const std::string& run_id, const nn::PolicyWeights& w) {
  PolicyWeightsMsg m;
  m.run_id = run_id;
  m.version = static_cast<uint64_t>(w.version);
  m.architecture = w.fingerprint;
  m.robot_params.assign(w.robots.begin(), w.robots.end());
  m.checksum = WeightsChecksum(m);
  return m;
}

nn::PolicyWeights FromWeightsMsg(const PolicyWeightsMsg& m) {
  nn::PolicyWeights w;
  w.version = static_cast<int64_t>(m.version);
  w.fingerprint = m.architecture;
  for (size_t r = 0; r < w.robots.size() && r < m.robot_params.size(); ++r) {
    w.robots[r] = m.robot_params[r];
  }
  return w;
}

EpisodeStatsMsg ToEpisodeStatsMsg(const std::string& run_id, const EpisodeSummary& s) {
  EpisodeStatsMsg m;
  m.run_id = run_id;
  m.actor_id = s.actor;
  m.env_id = s.env;
  m.episode_id = s.episode;
  m.outcome = s.outcome;
  m.nav_time = static_cast<float>(s.nav_time);
  m.afe = static_cast<float>(s.afe);
  const double ext_sum = std::accumulate(s.ext_return.begin(), s.ext_return.end(), 0.0);
  m.return_ext = static_cast<float>(ext_sum / static_cast<double>(nn::kRobots));
  m.return_int = static_cast<float>(s.int_return);
  m.policy_version = s.policy_version;
  m.steps = s.steps;
  return m;
}

}  // namespace cemrrl::idl
