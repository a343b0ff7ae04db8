// The idl bridge (nn records <-> DDS messages): every float survives bit for bit, next_obs
// travels only on the last step and is rebuilt from the next step's obs, a trajectory with
// broken step order is refused, weights carry a valid checksum.
#include <gtest/gtest.h>

#include "cemrrl/idl/bridge.h"
#include "cemrrl/idl/validate.h"

namespace cemrrl::idl {
namespace {

constexpr int kObs = 4, kJoint = 5;

nn::Step MakeStep(int t, bool last) {
  nn::Step s;
  for (int i = 0; i < nn::kRobots * kObs; ++i) {
    // Exactly representable, so o_{t+1} of step t equals o of step t+1 as the sim's does.
    s.obs.push_back(static_cast<float>(100 * t + i) + 0.5f);
    s.next_obs.push_back(static_cast<float>(100 * (t + 1) + i) + 0.5f);
  }
  for (int i = 0; i < kJoint; ++i) {
    s.joint.push_back(-0.3f * t + i);
    s.next_joint.push_back(-0.3f * (t + 1) + i);
  }
  for (int i = 0; i < nn::kJointAction; ++i) s.action[i] = 0.01f * (i + t);
  for (int r = 0; r < nn::kRobots; ++r) {
    s.log_prob[r] = -1.5f - r;
    s.reward[r] = 0.25f * r - t;
  }
  s.r_int = 0.125f * t;
  s.terminated = last;
  return s;
}

std::vector<nn::Step> MakeEpisode(int n) {
  std::vector<nn::Step> steps;
  for (int t = 0; t < n; ++t) steps.push_back(MakeStep(t, t + 1 == n));
  return steps;
}

TEST(Bridge, TransitionCarriesNextObsOnlyOnTheLastStep) {
  const nn::StepInfo info{2, 1, 9, 0, 4};
  TransitionMsg m;
  ToTransitionMsg("run", info, MakeStep(0, false), Outcome::kCollision, &m);
  EXPECT_TRUE(m.step.next_obs.empty());
  EXPECT_EQ(m.step.outcome, Outcome::kRunning);  // only the last step names the outcome
  ToTransitionMsg("run", info, MakeStep(0, true), Outcome::kCollision, &m);
  EXPECT_EQ(m.step.next_obs.size(), static_cast<size_t>(nn::kRobots * kObs));
  EXPECT_EQ(m.step.outcome, Outcome::kCollision);
  const nn::StepInfo back = InfoOf(m);
  EXPECT_EQ(back.actor, 2);
  EXPECT_EQ(back.env, 1);
  EXPECT_EQ(back.episode, 9u);
  EXPECT_EQ(back.policy_version, 4);
}

TEST(Bridge, TrajectoryRoundTripIsExact) {
  const std::vector<nn::Step> steps = MakeEpisode(4);
  TrajectoryMsg m;
  ToTrajectoryMsg("run", nn::StepInfo{1, 0, 3, 0, 7}, steps, 0.0123456789012345, 42, &m);
  EXPECT_EQ(m.beta, 0.0123456789012345);
  EXPECT_EQ(m.intrinsic_version, 42u);
  nn::StepInfo first;
  std::vector<nn::Step> back;
  ASSERT_TRUE(FromTrajectoryMsg(m, &first, &back).ok());
  EXPECT_EQ(first.episode, 3u);
  EXPECT_EQ(first.policy_version, 7);
  ASSERT_EQ(back.size(), steps.size());
  for (size_t t = 0; t < steps.size(); ++t) {
    EXPECT_EQ(back[t].obs, steps[t].obs);
    EXPECT_EQ(back[t].next_obs, steps[t].next_obs) << "next_obs rebuilt at t=" << t;
    EXPECT_EQ(back[t].joint, steps[t].joint);
    EXPECT_EQ(back[t].next_joint, steps[t].next_joint);
    EXPECT_EQ(back[t].action, steps[t].action);
    EXPECT_EQ(back[t].log_prob, steps[t].log_prob);
    EXPECT_EQ(back[t].reward, steps[t].reward);
    EXPECT_EQ(back[t].r_int, steps[t].r_int);
    EXPECT_EQ(back[t].terminated, steps[t].terminated);
    EXPECT_EQ(back[t].success, steps[t].success);
  }
}

// The leader's success survives both topics (the AC learner's followers bootstrap there).
TEST(Bridge, SuccessSurvivesTransitionAndTrajectory) {
  for (const bool success : {false, true}) {
    std::vector<nn::Step> steps = MakeEpisode(3);
    steps.back().success = success;
    TransitionMsg t;
    ToTransitionMsg("run", nn::StepInfo{0, 0, 1, 2, 0}, steps.back(),
                    success ? Outcome::kSuccess : Outcome::kCollision, &t);
    nn::Step one;
    FromStepMsg(t.step, &one);
    EXPECT_EQ(one.success, success);
    EXPECT_TRUE(one.terminated);

    TrajectoryMsg m;
    ToTrajectoryMsg("run", nn::StepInfo{0, 0, 1, 0, 0}, steps, 0.01, 1, &m);
    EXPECT_EQ(m.steps.back().outcome, success ? Outcome::kSuccess : Outcome::kCollision);
    EXPECT_EQ(m.steps.front().outcome, Outcome::kRunning);
    nn::StepInfo first;
    std::vector<nn::Step> back;
    ASSERT_TRUE(FromTrajectoryMsg(m, &first, &back).ok());
    EXPECT_EQ(back.back().success, success);
    EXPECT_FALSE(back.front().success);
  }
}

TEST(Bridge, TrajectoryWithBrokenOrderIsRefused) {
  TrajectoryMsg m;
  ToTrajectoryMsg("run", nn::StepInfo{}, MakeEpisode(3), 0.0, 0, &m);
  nn::StepInfo first;
  std::vector<nn::Step> back;
  TrajectoryMsg swapped = m;
  std::swap(swapped.steps[0], swapped.steps[1]);
  EXPECT_FALSE(FromTrajectoryMsg(swapped, &first, &back).ok());
  TrajectoryMsg early = m;
  early.steps[1].terminated = true;
  EXPECT_FALSE(FromTrajectoryMsg(early, &first, &back).ok());
}

TEST(Bridge, WeightsChecksumValidatesAndRoundTrips) {
  nn::PolicyWeights w;
  w.version = 5;
  w.fingerprint = 77;
  for (int r = 0; r < nn::kRobots; ++r) w.robots[r] = {1.0f * r, 2.5f, -3.0f};
  const PolicyWeightsMsg m = ToWeightsMsg("run", w);
  ExpectedLayout layout;
  layout.run_id = "run";
  layout.architectures = {77};
  layout.param_counts = {3, 3, 3};
  EXPECT_FALSE(Check(m, layout).has_value());
  const nn::PolicyWeights back = FromWeightsMsg(m);
  EXPECT_EQ(back.version, 5);
  EXPECT_EQ(back.fingerprint, 77u);
  EXPECT_EQ(back.robots, w.robots);
}

TEST(Bridge, EpisodeStatsNarrowTheRobotMeanOnce) {
  EpisodeSummary s;
  s.ext_return = {1.0, 2.0, 4.0000001};
  s.nav_time = 10.25;
  s.afe = 0.1;
  const EpisodeStatsMsg m = ToEpisodeStatsMsg("run", s);
  EXPECT_EQ(m.return_ext, static_cast<float>((1.0 + 2.0 + 4.0000001) / 3.0));
  EXPECT_EQ(m.nav_time, 10.25f);
  EXPECT_EQ(m.afe, static_cast<float>(0.1));
}

}  // namespace
}  // namespace cemrrl::idl
