// Helpers shared by the tests/idl/dds_*_test.cc files: unique run ids, a per-process
// domain id (parallel ctest runs stay apart) and fully populated sample messages.
#pragma once

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/validate.h"

namespace cemrrl::idl::testing {

using std::chrono::milliseconds;

// Domain 100..199 from the pid, or $CEMRRL_DDS_TEST_DOMAIN (set for child processes).
inline uint32_t TestDomain() {
  if (const char* d = std::getenv("CEMRRL_DDS_TEST_DOMAIN")) return std::atoi(d);
  return 100 + static_cast<uint32_t>(getpid()) % 100;
}

// A run id no other test or process uses.
inline std::string UniqueRunId(const std::string& tag) {
  static std::atomic<int> counter{0};
  return "test-" + tag + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
}

inline Participant MakeParticipant() {
  Result<Participant> p = Participant::Create({TestDomain(), ""});
  if (!p.ok()) std::abort();
  return std::move(p).value();
}

// The CEMRRL paper layout: 3 robots, 79-float MLP obs, 57-float joint obs, 2-D actions.
inline ExpectedLayout MakeLayout(const std::string& run_id) {
  ExpectedLayout layout;
  layout.run_id = run_id;
  layout.num_robots = 3;
  layout.obs_dim = 79;
  layout.joint_obs_dim = 57;
  layout.action_dim = 2;
  layout.architectures = {0xC0FFEEull};
  return layout;
}

// Distinct, seed-dependent values so a field mix-up cannot go unnoticed.
inline std::vector<float> Ramp(size_t n, float base) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = base + 0.001f * static_cast<float>(i);
  return v;
}

inline StepMsg MakeStep(const ExpectedLayout& l, uint32_t t, bool last) {
  StepMsg s;
  const size_t r = l.num_robots;
  s.t = t;
  s.policy_version = 7 + t;
  s.obs = Ramp(r * l.obs_dim, 1.0f + t);
  s.joint_obs = Ramp(l.joint_obs_dim, 2.0f + t);
  s.next_joint_obs = Ramp(l.joint_obs_dim, 3.0f + t);
  s.action = Ramp(r * l.action_dim, -0.5f);
  s.log_prob = Ramp(r, -1.5f);
  s.reward_ext = Ramp(r, 0.25f);
  if (last) {
    s.truncated = true;
    s.outcome = Outcome::kTimeout;
    s.next_obs = Ramp(r * l.obs_dim, 4.0f + t);
  }
  return s;
}

inline TransitionMsg MakeTransition(const ExpectedLayout& l, uint32_t t, bool last = false) {
  TransitionMsg m;
  m.run_id = l.run_id;
  m.actor_id = 2;
  m.env_id = 5;
  m.episode_id = 1234567890123ull;
  m.step = MakeStep(l, t, last);
  return m;
}

inline PolicyWeightsMsg MakeWeights(const ExpectedLayout& l, uint64_t version,
                                    size_t params_per_robot = 1000) {
  PolicyWeightsMsg w;
  w.run_id = l.run_id;
  w.version = version;
  w.architecture = l.architectures.front();
  for (uint32_t i = 0; i < l.num_robots; ++i) {
    w.robot_params.push_back(Ramp(params_per_robot, static_cast<float>(version + i)));
  }
  w.checksum = WeightsChecksum(w);
  return w;
}

// Takes until `want` samples arrived or `timeout` passed; returns all taken.
template <typename T>
std::vector<T> TakeAtLeast(Reader<T>& reader, size_t want, milliseconds timeout) {
  std::vector<T> all, batch;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (all.size() < want && std::chrono::steady_clock::now() < deadline) {
    Result<size_t> n = reader.Take(&batch, 256, milliseconds(50));
    if (!n.ok()) break;
    for (T& m : batch) all.push_back(std::move(m));
  }
  return all;
}

}  // namespace cemrrl::idl::testing
