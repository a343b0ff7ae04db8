// Malformed samples (wrong dims, NaN, wrong fingerprint, bad checksum, stale run id) are
// dropped and counted per cause — through real DDS and as pure checks — never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

}  // namespace
}  // namespace cemrrl::idl
