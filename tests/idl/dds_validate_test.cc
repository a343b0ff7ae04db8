// Malformed samples (wrong dims, NaN, wrong fingerprint, bad checksum, stale run id) are
// dropped and counted per cause — through real DDS and as pure checks — never a crash.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "dds_test_util.h"

namespace cemrrl::idl {
namespace {

using testing::milliseconds;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

size_t Count(const Validator& v, RejectCause cause) {
  return v.counters().by_cause[static_cast<size_t>(cause)];
}

TEST(DdsValidate, MalformedTransitionsOverDdsAreDroppedAndCounted) {
  const std::string run = testing::UniqueRunId("val-tr");
  const ExpectedLayout l = testing::MakeLayout(run);
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  Result<Reader<TransitionMsg>> reader = Reader<TransitionMsg>::Create(p, *topic, run);
  Result<Writer<TransitionMsg>> writer = Writer<TransitionMsg>::Create(p, *topic, run);
  ASSERT_TRUE(reader.ok() && writer.ok());
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());

  std::vector<TransitionMsg> sent;
  sent.push_back(testing::MakeTransition(l, 0));                // good
  sent.push_back(testing::MakeTransition(l, 1));
  sent.back().step.obs.pop_back();                              // dims
  sent.push_back(testing::MakeTransition(l, 2));
  sent.back().step.joint_obs[10] = kNaN;                        // non-finite
  sent.push_back(testing::MakeTransition(l, 3));
  sent.back().run_id = "stale-run";                             // run id
  sent.push_back(testing::MakeTransition(l, 4, /*last=*/true)); // good
  sent.push_back(testing::MakeTransition(l, 5, /*last=*/true));
  sent.back().step.next_obs.clear();                            // dims: last step w/o next_obs
  sent.push_back(testing::MakeTransition(l, 6));
  sent.back().step.reward_ext[0] = std::numeric_limits<float>::infinity();  // non-finite
  for (const TransitionMsg& m : sent) ASSERT_TRUE(writer->Write(m).ok());

  std::vector<TransitionMsg> got = testing::TakeAtLeast(*reader, sent.size(), milliseconds(3000));
  ASSERT_EQ(got.size(), sent.size());
  Validator validator(l);
  EXPECT_EQ(validator.DropInvalid(&got), 5u);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].step.t, 0u);
  EXPECT_EQ(got[1].step.t, 4u);
  EXPECT_EQ(Count(validator, RejectCause::kDims), 2u);
  EXPECT_EQ(Count(validator, RejectCause::kNonFinite), 2u);
  EXPECT_EQ(Count(validator, RejectCause::kRunId), 1u);
  EXPECT_EQ(validator.counters().total(), 5u);
}

TEST(DdsValidate, MalformedWeightsOverDdsAreDroppedAndCounted) {
  const std::string run = testing::UniqueRunId("val-w");
  ExpectedLayout l = testing::MakeLayout(run);
  l.param_counts = {1000, 1000, 1000};
  Participant p = testing::MakeParticipant();
  Result<Topic<PolicyWeightsMsg>> topic = Topic<PolicyWeightsMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  Result<Writer<PolicyWeightsMsg>> writer = Writer<PolicyWeightsMsg>::Create(p, *topic, run);
  ASSERT_TRUE(writer.ok());
  Validator validator(l);

  PolicyWeightsMsg fingerprint = testing::MakeWeights(l, 1);
  fingerprint.architecture = 0xBAD;
  fingerprint.checksum = WeightsChecksum(fingerprint);
  PolicyWeightsMsg checksum = testing::MakeWeights(l, 2);
  checksum.robot_params[1][500] += 1.0f;  // corrupted after summing
  PolicyWeightsMsg dims = testing::MakeWeights(l, 3, 999);
  PolicyWeightsMsg nan = testing::MakeWeights(l, 4);
  nan.robot_params[2][0] = kNaN;
  nan.checksum = WeightsChecksum(nan);
  PolicyWeightsMsg good = testing::MakeWeights(l, 5);
  // Keep-last 1: take each one before sending the next, as an actor would see them.
  Result<Reader<PolicyWeightsMsg>> reader = Reader<PolicyWeightsMsg>::Create(p, *topic, run);
  ASSERT_TRUE(reader.ok());
  std::vector<bool> accepted;
  for (const PolicyWeightsMsg* w : {&fingerprint, &checksum, &dims, &nan, &good}) {
    ASSERT_TRUE(writer->Write(*w).ok());
    std::vector<PolicyWeightsMsg> got = testing::TakeAtLeast(*reader, 1, milliseconds(3000));
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].version, w->version);
    accepted.push_back(validator.Accept(got[0]));
  }
  EXPECT_EQ(accepted, (std::vector<bool>{false, false, false, false, true}));
  EXPECT_EQ(Count(validator, RejectCause::kFingerprint), 1u);
  EXPECT_EQ(Count(validator, RejectCause::kChecksum), 1u);
  EXPECT_EQ(Count(validator, RejectCause::kDims), 1u);
  EXPECT_EQ(Count(validator, RejectCause::kNonFinite), 1u);
}

TEST(DdsValidate, ChecksumCoversEveryParameterAndTheHeader) {
  const ExpectedLayout l = testing::MakeLayout("run");
  const PolicyWeightsMsg base = testing::MakeWeights(l, 9, 101);  // odd count: tail float
  PolicyWeightsMsg tail = base;
  tail.robot_params[2][100] = 7.0f;
  PolicyWeightsMsg version = base;
  version.version = 10;
  PolicyWeightsMsg moved = base;  // same floats, split differently between robots
  moved.robot_params[0].push_back(moved.robot_params[1].front());
  moved.robot_params[1].erase(moved.robot_params[1].begin());
  EXPECT_EQ(WeightsChecksum(base), base.checksum);
  EXPECT_NE(WeightsChecksum(tail), base.checksum);
  EXPECT_NE(WeightsChecksum(version), base.checksum);
  EXPECT_NE(WeightsChecksum(moved), base.checksum);
}

TEST(DdsValidate, TrajectoryStatsAndStatusChecks) {
  const ExpectedLayout l = testing::MakeLayout("run-x");
  TrajectoryMsg t;
  t.run_id = "run-x";
  for (uint32_t i = 0; i < 3; ++i) t.steps.push_back(testing::MakeStep(l, i, i == 2));
  t.r_int = {0.1f, 0.2f, 0.3f};
  EXPECT_FALSE(Check(t, l).has_value());
  TrajectoryMsg short_r = t;
  short_r.r_int.pop_back();
  EXPECT_EQ(Check(short_r, l)->cause, RejectCause::kDims);
  TrajectoryMsg bad_step = t;
  bad_step.steps[1].action.push_back(0.0f);
  std::optional<Rejection> r = Check(bad_step, l);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->cause, RejectCause::kDims);
  EXPECT_NE(r->detail.find("steps[1].action"), std::string::npos) << r->detail;
  TrajectoryMsg nan_r = t;
  nan_r.r_int[0] = kNaN;
  EXPECT_EQ(Check(nan_r, l)->cause, RejectCause::kNonFinite);

  EpisodeStatsMsg e;
  e.run_id = "run-x";
  EXPECT_FALSE(Check(e, l).has_value());
  e.afe = kNaN;
  EXPECT_EQ(Check(e, l)->cause, RejectCause::kNonFinite);
  e.afe = 0.0f;
  e.outcome = static_cast<Outcome>(9);
  EXPECT_EQ(Check(e, l)->cause, RejectCause::kOther);

  StatusMsg s;
  s.run_id = "other";
  EXPECT_EQ(Check(s, l)->cause, RejectCause::kRunId);
}

TEST(DdsValidate, RejectsAreCountedEveryTimeButDoNotStopGoodSamples) {
  const ExpectedLayout l = testing::MakeLayout("run-y");
  Validator validator(l);
  std::vector<TransitionMsg> batch;
  for (uint32_t i = 0; i < 100; ++i) {
    batch.push_back(testing::MakeTransition(l, i));
    if (i % 2 == 1) batch.back().step.log_prob.clear();
  }
  EXPECT_EQ(validator.DropInvalid(&batch), 50u);
  ASSERT_EQ(batch.size(), 50u);
  for (size_t i = 0; i < batch.size(); ++i) EXPECT_EQ(batch[i].step.t, 2 * i);
  EXPECT_EQ(Count(validator, RejectCause::kDims), 50u);
}

// The rejection of `msg` has `cause` and names `field` in its detail.
template <typename T>
void ExpectRejected(const T& msg, const ExpectedLayout& l, RejectCause cause,
                    const std::string& field) {
  const std::optional<Rejection> r = Check(msg, l);
  ASSERT_TRUE(r.has_value()) << "accepted; expected a rejection naming " << field;
  EXPECT_EQ(r->cause, cause) << r->detail;
  EXPECT_NE(r->detail.find(field), std::string::npos) << r->detail;
}

TrajectoryMsg MakeTrajectory(const ExpectedLayout& l, uint32_t steps) {
  TrajectoryMsg t;
  t.run_id = l.run_id;
  t.actor_id = 2;
  t.env_id = 5;
  for (uint32_t i = 0; i < steps; ++i) t.steps.push_back(testing::MakeStep(l, i, i + 1 == steps));
  t.r_int.assign(steps, 0.5f);
  t.beta = 0.01;
  return t;
}

EpisodeStatsMsg MakeStats(const ExpectedLayout& l) {
  EpisodeStatsMsg e;
  e.run_id = l.run_id;
  e.actor_id = 2;
  e.env_id = 5;
  e.outcome = Outcome::kSuccess;
  e.nav_time = 12.5f;
  e.afe = 0.1f;
  e.return_ext = 3.0f;
  e.return_int = 1.0f;
  e.steps = 50;
  return e;
}

// The layout a learner builds for a run of 3 actors x 6 envs with episodes of <= 84 steps:
// the test samples' actor 2 / env 5 are the last ids inside it.
ExpectedLayout RangedLayout(const std::string& run) {
  ExpectedLayout l = testing::MakeLayout(run);
  l.num_actors = 3;
  l.envs_per_actor = 6;
  l.max_steps = 84;
  return l;
}

TEST(DdsValidate, StreamIdsOutsideTheRunsRangeAreRefused) {
  const ExpectedLayout l = RangedLayout("run-ids");
  const TransitionMsg good = testing::MakeTransition(l, 0);
  EXPECT_FALSE(Check(good, l).has_value());
  TransitionMsg actor = good;
  actor.actor_id = 3;
  ExpectRejected(actor, l, RejectCause::kOther, "actor_id 3 out of range 0..2");
  TransitionMsg env = good;
  env.env_id = 6;
  ExpectRejected(env, l, RejectCause::kOther, "env_id 6 of actor 2 out of range 0..5");
  TransitionMsg huge = good;
  huge.actor_id = UINT32_MAX;
  ExpectRejected(huge, l, RejectCause::kOther, "actor_id");

  const TrajectoryMsg t = MakeTrajectory(l, 3);
  EXPECT_FALSE(Check(t, l).has_value());
  TrajectoryMsg t_actor = t;
  t_actor.actor_id = 7;
  ExpectRejected(t_actor, l, RejectCause::kOther, "actor_id 7");
  TrajectoryMsg t_env = t;
  t_env.env_id = 100;
  ExpectRejected(t_env, l, RejectCause::kOther, "env_id 100");

  const EpisodeStatsMsg e = MakeStats(l);
  EXPECT_FALSE(Check(e, l).has_value());
  EpisodeStatsMsg e_actor = e;
  e_actor.actor_id = 3;
  ExpectRejected(e_actor, l, RejectCause::kOther, "actor_id 3");
  EpisodeStatsMsg e_env = e;
  e_env.env_id = 6;
  ExpectRejected(e_env, l, RejectCause::kOther, "env_id 6");

  // 0 = unchecked: receivers without per-stream state keep accepting any id.
  const ExpectedLayout open = testing::MakeLayout("run-ids");
  EXPECT_FALSE(Check(huge, open).has_value());
  EXPECT_FALSE(Check(e_actor, open).has_value());
}

TEST(DdsValidate, AcknowledgementsAreWholeAndOfTheRunsStreams) {
  const ExpectedLayout l = RangedLayout("run-acks");  // 3 actors x 6 envs
  StatusMsg s;
  s.run_id = l.run_id;
  s.role = "learner-ac";
  s.acked = {2, 5, 99, 1000, 1001};  // everything held is checkpointed
  EXPECT_FALSE(Check(s, l).has_value());
  StatusMsg torn = s;
  torn.acked.pop_back();
  ExpectRejected(torn, l, RejectCause::kDims, "acked has 4 words");
  StatusMsg nothing_checkpointed = s;
  nothing_checkpointed.acked[4] = 0;
  EXPECT_FALSE(Check(nothing_checkpointed, l).has_value());
  StatusMsg ahead = s;
  ahead.acked[4] = 1002;
  ExpectRejected(ahead, l, RejectCause::kOther, "checkpointed episode beyond the held one");
  StatusMsg top = s;
  top.acked[3] = UINT64_MAX;
  top.acked[4] = UINT64_MAX;
  EXPECT_FALSE(Check(top, l).has_value());
  StatusMsg foreign = s;
  foreign.acked[0] = 3;
  ExpectRejected(foreign, l, RejectCause::kOther, "acked: actor_id 3 out of range");
  StatusMsg wide = s;
  wide.acked[1] = uint64_t{1} << 32;
  ExpectRejected(wide, l, RejectCause::kOther, "beyond 32 bits");
  StatusMsg flood = s;
  for (int i = 0; i < 18; ++i) flood.acked.insert(flood.acked.end(), {0, 0, 1, 1, 0});
  ExpectRejected(flood, l, RejectCause::kDims, "acked names 19 streams, the run has 18");
}

TEST(DdsValidate, RewardsBeyondTheBoundAreRefused) {
  const ExpectedLayout l = RangedLayout("run-r");
  TransitionMsg edge = testing::MakeTransition(l, 1);
  edge.step.reward_ext = {kMaxAbsStepReward, -kMaxAbsStepReward, 0.0f};
  EXPECT_FALSE(Check(edge, l).has_value());
  TransitionMsg big = edge;
  big.step.reward_ext[1] = -2e6f;
  ExpectRejected(big, l, RejectCause::kOther, "reward_ext[1] = -2e+06");
  TransitionMsg inf = edge;
  inf.step.reward_ext[2] = -std::numeric_limits<float>::infinity();
  ExpectRejected(inf, l, RejectCause::kNonFinite, "reward_ext[2]");

  TrajectoryMsg t = MakeTrajectory(l, 3);
  t.r_int[2] = -kMaxAbsStepReward;
  EXPECT_FALSE(Check(t, l).has_value());
  t.r_int[2] = 5e6f;
  ExpectRejected(t, l, RejectCause::kOther, "r_int[2] = 5e+06");
  TrajectoryMsg t_step = MakeTrajectory(l, 3);
  t_step.steps[1].reward_ext[0] = 1e9f;
  ExpectRejected(t_step, l, RejectCause::kOther, "steps[1].reward_ext[0]");
}

TEST(DdsValidate, StepIndexAndEpisodeLengthAreBoundedByMaxSteps) {
  const ExpectedLayout l = RangedLayout("run-t");
  EXPECT_FALSE(Check(testing::MakeTransition(l, 83), l).has_value());
  ExpectRejected(testing::MakeTransition(l, 84), l, RejectCause::kOther, "t = 84");
  ExpectRejected(testing::MakeTransition(l, UINT32_MAX), l, RejectCause::kOther, "t = ");
  EXPECT_FALSE(Check(MakeTrajectory(l, 84), l).has_value());
  ExpectRejected(MakeTrajectory(l, 85), l, RejectCause::kDims, "85 steps");
  EpisodeStatsMsg e = MakeStats(l);
  e.steps = 84;
  EXPECT_FALSE(Check(e, l).has_value());
  e.steps = 85;
  ExpectRejected(e, l, RejectCause::kOther, "85 steps");
}

// Branches an audit found untested; each names its field.
TEST(DdsValidate, EmptyTrajectoryAndNonFiniteBetaAreRefused) {
  const ExpectedLayout l = RangedLayout("run-b");
  const TrajectoryMsg good = MakeTrajectory(l, 2);
  EXPECT_FALSE(Check(good, l).has_value());
  TrajectoryMsg empty = good;
  empty.steps.clear();
  empty.r_int.clear();
  ExpectRejected(empty, l, RejectCause::kDims, "no steps");
  for (double beta : {std::numeric_limits<double>::quiet_NaN(),
                      std::numeric_limits<double>::infinity(),
                      -std::numeric_limits<double>::infinity()}) {
    TrajectoryMsg bad = good;
    bad.beta = beta;
    ExpectRejected(bad, l, RejectCause::kNonFinite, "beta");
  }
  TrajectoryMsg foreign = good;
  foreign.run_id = "other-run";
  ExpectRejected(foreign, l, RejectCause::kRunId, "other-run");
}

TEST(DdsValidate, WeightsWithAWrongRobotCountOrRunIdAreRefused) {
  ExpectedLayout l = RangedLayout("run-w2");
  l.param_counts = {100, 100, 100};
  const PolicyWeightsMsg good = testing::MakeWeights(l, 3, 100);
  EXPECT_FALSE(Check(good, l).has_value());
  PolicyWeightsMsg two = good;
  two.robot_params.pop_back();
  two.checksum = WeightsChecksum(two);  // well formed but for the count
  ExpectRejected(two, l, RejectCause::kDims, "robot_params has 2 robots, expected 3");
  PolicyWeightsMsg four = good;
  four.robot_params.push_back(four.robot_params.back());
  four.checksum = WeightsChecksum(four);
  ExpectRejected(four, l, RejectCause::kDims, "robot_params has 4 robots");
  PolicyWeightsMsg foreign = good;
  foreign.run_id = "another-run";  // not part of the checksum: only the run id check stops it
  ExpectRejected(foreign, l, RejectCause::kRunId, "another-run");
}

TEST(DdsValidate, NonFiniteEpisodeStatsAndStatusFieldsAreRefused) {
  const ExpectedLayout l = RangedLayout("run-s");
  const EpisodeStatsMsg good = MakeStats(l);
  EXPECT_FALSE(Check(good, l).has_value());
  const struct {
    float EpisodeStatsMsg::*field;
    const char* name;
  } stats_fields[] = {{&EpisodeStatsMsg::nav_time, "nav_time"},
                      {&EpisodeStatsMsg::afe, "afe"},
                      {&EpisodeStatsMsg::return_ext, "return_ext"},
                      {&EpisodeStatsMsg::return_int, "return_int"}};
  for (const auto& f : stats_fields) {
    for (float bad : {kNaN, std::numeric_limits<float>::infinity()}) {
      EpisodeStatsMsg e = good;
      e.*f.field = bad;
      ExpectRejected(e, l, RejectCause::kNonFinite, f.name);
    }
  }
  EpisodeStatsMsg outcome = good;
  outcome.outcome = static_cast<Outcome>(4);
  ExpectRejected(outcome, l, RejectCause::kOther, "outcome 4 out of range");

  StatusMsg s;
  s.run_id = l.run_id;
  s.steps_per_s = 100.0f;
  s.updates_per_s = 2.0f;
  EXPECT_FALSE(Check(s, l).has_value());
  StatusMsg steps = s;
  steps.steps_per_s = std::numeric_limits<float>::infinity();
  ExpectRejected(steps, l, RejectCause::kNonFinite, "steps_per_s");
  StatusMsg updates = s;
  updates.updates_per_s = kNaN;
  ExpectRejected(updates, l, RejectCause::kNonFinite, "updates_per_s");
  StatusMsg wait = s;
  wait.wait_s = kNaN;
  ExpectRejected(wait, l, RejectCause::kNonFinite, "wait_s");
  StatusMsg blocked = s;
  blocked.blocked_s = -std::numeric_limits<float>::infinity();
  ExpectRejected(blocked, l, RejectCause::kNonFinite, "blocked_s");
}

TEST(DdsValidate, StepOutcomeAndNextJointObsSizeAreChecked) {
  const ExpectedLayout l = RangedLayout("run-o");
  const TransitionMsg good = testing::MakeTransition(l, 4, /*last=*/true);
  EXPECT_FALSE(Check(good, l).has_value());
  TransitionMsg outcome = good;
  outcome.step.outcome = static_cast<Outcome>(200);
  ExpectRejected(outcome, l, RejectCause::kOther, "outcome 200 out of range 0..3");
  TransitionMsg short_next = good;
  short_next.step.next_joint_obs.pop_back();
  ExpectRejected(short_next, l, RejectCause::kDims, "next_joint_obs has 56 floats, expected 57");
  TransitionMsg long_next = good;
  long_next.step.next_joint_obs.push_back(0.0f);
  ExpectRejected(long_next, l, RejectCause::kDims, "next_joint_obs");
  TransitionMsg empty_next = good;
  empty_next.step.next_joint_obs.clear();  // "always filled", also inside an episode
  ExpectRejected(empty_next, l, RejectCause::kDims, "next_joint_obs has 0 floats");
}

// A flood with a new actor id per sample, through real DDS: every sample is refused as
// out of range, counted under one cause, and a good sample behind the flood still passes.
TEST(DdsValidate, AFloodOfNewActorIdsOverDdsIsRefusedAndCounted) {
  const std::string run = testing::UniqueRunId("val-flood");
  const ExpectedLayout l = RangedLayout(run);
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  Result<Reader<TransitionMsg>> reader = Reader<TransitionMsg>::Create(p, *topic, run);
  Result<Writer<TransitionMsg>> writer = Writer<TransitionMsg>::Create(p, *topic, run);
  ASSERT_TRUE(reader.ok() && writer.ok());
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());

  constexpr uint32_t kFlood = 500;  // bounded: a few MB through loopback
  Validator validator(l);
  TransitionMsg m = testing::MakeTransition(l, 0);
  size_t taken = 0, accepted = 0;
  std::vector<TransitionMsg> batch;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  auto drain = [&](milliseconds wait) {
    Result<size_t> n = reader->Take(&batch, 256, wait);
    ASSERT_TRUE(n.ok());
    taken += batch.size();
    validator.DropInvalid(&batch);
    accepted += batch.size();
  };
  for (uint32_t i = 0; i < kFlood; ++i) {
    m.actor_id = 3 + i;  // every one a new stream, all beyond num_actors = 3
    while (!writer->Write(m).ok()) {  // the keep-all reader queue is full: drain it
      ASSERT_LT(std::chrono::steady_clock::now(), deadline);
      drain(milliseconds(10));
    }
  }
  const TransitionMsg good = testing::MakeTransition(l, 1);
  ASSERT_TRUE(writer->Write(good).ok());
  while (taken < kFlood + 1 && std::chrono::steady_clock::now() < deadline) {
    drain(milliseconds(50));
  }
  EXPECT_EQ(taken, kFlood + 1u);
  EXPECT_EQ(accepted, 1u);
  EXPECT_EQ(Count(validator, RejectCause::kOther), kFlood);
  EXPECT_EQ(validator.counters().total(), kFlood);
}

}  // namespace
}  // namespace cemrrl::idl
