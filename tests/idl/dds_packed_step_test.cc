// A Step travels as one packed float sequence plus per-field lengths (cemrrl_topics.idl):
// every field must come back at its own offset and size, and wrong dims must still reach
// the Validator as wrong dims (the packing must not hide or repair them).
#include <gtest/gtest.h>

#include "dds_test_util.h"

namespace cemrrl::idl {
namespace {

using testing::MakeLayout;
using testing::MakeParticipant;
using testing::MakeTransition;
using testing::milliseconds;
using testing::Ramp;
using testing::UniqueRunId;

// Writes msgs and takes them back through ONE reused batch vector (copying each out), so
// the reader's vectors are refilled with shrinking and growing field sizes.
std::vector<TransitionMsg> RoundTrip(const std::vector<TransitionMsg>& msgs,
                                     const std::string& run) {
  Participant p = MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  Result<Reader<TransitionMsg>> reader = Reader<TransitionMsg>::Create(p, *topic, run);
  Result<Writer<TransitionMsg>> writer = Writer<TransitionMsg>::Create(p, *topic, run);
  EXPECT_TRUE(topic.ok() && reader.ok() && writer.ok());
  EXPECT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());
  std::vector<TransitionMsg> got, batch;
  for (const TransitionMsg& m : msgs) {
    EXPECT_TRUE(writer->Write(m).ok());
    const auto deadline = std::chrono::steady_clock::now() + milliseconds(3000);
    size_t n = 0;
    while (n == 0 && std::chrono::steady_clock::now() < deadline) {
      Result<size_t> r = reader->Take(&batch, 1, milliseconds(100));
      EXPECT_TRUE(r.ok());
      n = r.ok() ? *r : 0;
    }
    if (n == 1) got.push_back(batch[0]);  // copy: batch keeps its capacity
  }
  return got;
}

// Each field its own size and value range; empty fields in the middle and at the end.
TransitionMsg Ragged(const ExpectedLayout& l, size_t scale, bool empty_middle) {
  TransitionMsg m = MakeTransition(l, static_cast<uint32_t>(scale));
  StepMsg& s = m.step;
  s.obs = Ramp(3 * scale + 1, 100.0f);
  s.joint_obs = Ramp(scale + 2, 200.0f);
  s.next_joint_obs = Ramp(scale + 3, 300.0f);
  s.action = empty_middle ? std::vector<float>{} : Ramp(5, 400.0f);
  s.log_prob = Ramp(1, 500.0f);
  s.reward_ext = empty_middle ? std::vector<float>{} : Ramp(2, 600.0f);
  s.next_obs = scale % 2 == 0 ? Ramp(scale, 700.0f) : std::vector<float>{};
  return m;
}

TEST(DdsPackedStep, EveryFieldSurvivesWithItsOwnSize) {
  const std::string run = UniqueRunId("packed-ragged");
  const ExpectedLayout l = MakeLayout(run);
  std::vector<TransitionMsg> sent = {Ragged(l, 40, false), Ragged(l, 3, true),
                                     Ragged(l, 0, true), Ragged(l, 120, false),
                                     MakeTransition(l, 9, /*last=*/true)};
  sent[4].step.terminated = true;
  sent[4].step.outcome = Outcome::kSuccess;
  const std::vector<TransitionMsg> got = RoundTrip(sent, run);
  ASSERT_EQ(got.size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i], sent[i]) << "sample " << i;
    EXPECT_EQ(got[i].step.action.size(), sent[i].step.action.size()) << "sample " << i;
    EXPECT_EQ(got[i].step.next_obs.size(), sent[i].step.next_obs.size()) << "sample " << i;
  }
}

TEST(DdsPackedStep, TrajectoryStepsOfDifferentSizesKeepTheirBoundaries) {
  const std::string run = UniqueRunId("packed-trajectory");
  const ExpectedLayout l = MakeLayout(run);
  Participant p = MakeParticipant();
  Result<Topic<TrajectoryMsg>> topic = Topic<TrajectoryMsg>::Create(p);
  Result<Reader<TrajectoryMsg>> reader = Reader<TrajectoryMsg>::Create(p, *topic, run);
  Result<Writer<TrajectoryMsg>> writer = Writer<TrajectoryMsg>::Create(p, *topic, run);
  ASSERT_TRUE(topic.ok() && reader.ok() && writer.ok());
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());
  TrajectoryMsg t;
  t.run_id = run;
  t.episode_id = 5;
  for (size_t i = 0; i < 6; ++i) {
    t.steps.push_back(Ragged(l, 7 * i, i % 2 == 1).step);
    t.r_int.push_back(0.5f * static_cast<float>(i));
  }
  ASSERT_TRUE(writer->Write(t).ok());
  const std::vector<TrajectoryMsg> got = testing::TakeAtLeast(*reader, 1, milliseconds(3000));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], t);
}

TEST(DdsPackedStep, DimsMismatchesStillRejectedAfterTheWire) {
  const std::string run = UniqueRunId("packed-dims");
  const ExpectedLayout l = MakeLayout(run);
  std::vector<TransitionMsg> sent(5, MakeTransition(l, 1));
  sent[1].step.obs.pop_back();  // one float short
  // Same total float count as a good sample, moved between two fields: a decoder that
  // ignored the lengths would hand over a "valid" sample.
  sent[2].step.joint_obs.pop_back();
  sent[2].step.next_joint_obs.push_back(1.0f);
  sent[3].step.next_obs = Ramp(3 * 79, 9.0f);  // next_obs on a mid-episode step
  sent[4].step.log_prob.clear();
  const std::vector<TransitionMsg> got = RoundTrip(sent, run);
  ASSERT_EQ(got.size(), sent.size());
  Validator v(l);
  EXPECT_TRUE(v.Accept(got[0]));
  for (size_t i = 1; i < got.size(); ++i) EXPECT_FALSE(v.Accept(got[i])) << "sample " << i;
  EXPECT_EQ(v.counters().by_cause[static_cast<size_t>(RejectCause::kDims)], 4u);
  EXPECT_EQ(got[2].step.joint_obs.size(), 56u);
  EXPECT_EQ(got[2].step.next_joint_obs.size(), 58u);
}

}  // namespace
}  // namespace cemrrl::idl
