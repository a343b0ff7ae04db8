// Every message type survives write -> DDS (loopback.xml) -> take with all fields intact.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include "dds_test_util.h"

namespace cemrrl::idl {
namespace {

using testing::MakeLayout;
using testing::MakeParticipant;
using testing::milliseconds;
using testing::UniqueRunId;

// Writes msgs on a fresh topic/partition and returns what one reader took.
template <typename T>
std::vector<T> RoundTrip(const std::vector<T>& msgs, const std::string& run_id) {
  Participant p = MakeParticipant();
  Result<Topic<T>> topic = Topic<T>::Create(p);
  EXPECT_TRUE(topic.ok()) << topic.status().ToString();
  Result<Reader<T>> reader = Reader<T>::Create(p, *topic, run_id);
  Result<Writer<T>> writer = Writer<T>::Create(p, *topic, run_id);
  EXPECT_TRUE(reader.ok() && writer.ok());
  EXPECT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());
  for (const T& m : msgs) {
    Status s = writer->Write(m);
    EXPECT_TRUE(s.ok()) << s.ToString();
  }
  return testing::TakeAtLeast(*reader, msgs.size(), milliseconds(3000));
}

TEST(DdsRoundTrip, TransitionAllFieldsMidAndLastStep) {
  const std::string run = UniqueRunId("rt-transition");
  const ExpectedLayout l = MakeLayout(run);
  std::vector<TransitionMsg> sent = {testing::MakeTransition(l, 0),
                                     testing::MakeTransition(l, 1, /*last=*/true)};
  sent[1].step.terminated = true;
  sent[1].step.truncated = false;
  sent[1].step.outcome = Outcome::kCollision;
  sent[1].env_id = 9;  // a second instance (key = actor, env)
  sent[1].actor_instance = 0x8000'0000'0000'0001ull;  // all 64 bits
  std::vector<TransitionMsg> got = RoundTrip(sent, run);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], sent[0]);
  EXPECT_EQ(got[1], sent[1]);
  EXPECT_TRUE(got[0].step.next_obs.empty());
  EXPECT_EQ(got[1].step.next_obs.size(), 3u * 79u);
}

TEST(DdsRoundTrip, Trajectory) {
  const std::string run = UniqueRunId("rt-trajectory");
  const ExpectedLayout l = MakeLayout(run);
  TrajectoryMsg t;
  t.run_id = run;
  t.actor_id = 3;
  t.env_id = 1;
  t.episode_id = 77;
  t.actor_instance = 0xfeed'beef'0000'0042ull;
  t.intrinsic_version = 4242;
  for (uint32_t i = 0; i < 40; ++i) {
    t.steps.push_back(testing::MakeStep(l, i, i == 39));
    t.r_int.push_back(0.01f * static_cast<float>(i));
  }
  std::vector<TrajectoryMsg> got = RoundTrip(std::vector<TrajectoryMsg>{t}, run);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], t);
}

TEST(DdsRoundTrip, PolicyWeightsAndChecksumSurvive) {
  const std::string run = UniqueRunId("rt-weights");
  const ExpectedLayout l = MakeLayout(run);
  PolicyWeightsMsg w = testing::MakeWeights(l, 12, 25000);  // 0.3 MB
  std::vector<PolicyWeightsMsg> got = RoundTrip(std::vector<PolicyWeightsMsg>{w}, run);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], w);
  EXPECT_EQ(WeightsChecksum(got[0]), w.checksum);
}

TEST(DdsRoundTrip, EpisodeStats) {
  const std::string run = UniqueRunId("rt-stats");
  EpisodeStatsMsg e;
  e.run_id = run;
  e.actor_id = 4;
  e.env_id = 2;
  e.episode_id = 99;
  e.outcome = Outcome::kSuccess;
  e.nav_time = 12.5f;
  e.afe = 0.31f;
  e.return_ext = 101.25f;
  e.return_int = 3.5f;
  e.policy_version = 17;
  e.steps = 50;
  std::vector<EpisodeStatsMsg> got = RoundTrip(std::vector<EpisodeStatsMsg>{e}, run);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], e);
}

TEST(DdsRoundTrip, StatusWithRejectCounters) {
  const std::string run = UniqueRunId("rt-status");
  StatusMsg s;
  s.run_id = run;
  s.process_id = "actor-3";
  s.role = "actor";
  s.pid = 4321;
  s.steps = 1000000;
  s.updates = 12;
  s.policy_version = 5;
  for (int i = 0; i < kNumRejectCauses; ++i) s.rejects.by_cause[i] = 10 * i + 1;
  s.steps_per_s = 2500.5f;
  s.updates_per_s = 0.25f;
  s.wait_s = 12.5f;
  s.blocked_s = 0.75f;
  s.acked = {0, 0, 0xabcd'0000'0000'0001ull, 41, 40, 2, 5, 7, UINT64_MAX, 0};  // two streams
  std::vector<StatusMsg> got = RoundTrip(std::vector<StatusMsg>{s}, run);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], s);
  EXPECT_EQ(got[0].rejects.total(), s.rejects.total());
}

TEST(DdsRoundTrip, TakeTimesOutWithZeroAndReusesTheVector) {
  const std::string run = UniqueRunId("rt-timeout");
  Participant p = MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  Result<Reader<TransitionMsg>> reader = Reader<TransitionMsg>::Create(p, *topic, run);
  ASSERT_TRUE(reader.ok());
  std::vector<TransitionMsg> batch(3);  // stale contents must be cut to the count
  const auto start = std::chrono::steady_clock::now();
  Result<size_t> n = reader->Take(&batch, 16, milliseconds(100));
  const auto waited = std::chrono::steady_clock::now() - start;
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0u);
  EXPECT_TRUE(batch.empty());
  EXPECT_GE(waited, milliseconds(90));
  EXPECT_LT(waited, milliseconds(1000));
}

TEST(DdsRoundTrip, BadRunIdAndDomainAreErrorsNotCrashes) {
  Participant p = MakeParticipant();
  Result<Topic<StatusMsg>> topic = Topic<StatusMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  EXPECT_EQ(Writer<StatusMsg>::Create(p, *topic, "").status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(Reader<StatusMsg>::Create(p, *topic, "run*").status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(Participant::Create({999, ""}).status().code(), ErrorCode::kInvalidArgument);
}

// Cyclone refuses an unknown element. The wrapper used to deadlock on its own registry lock
// on that path, so a typo in a user's XML hung the process instead of naming the problem;
// the child gets 20 s before SIGALRM fails the test.
TEST(DdsRoundTrip, AConfigurationCycloneRefusesIsAnErrorNotAHang) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string bad =
      "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><Threads>"
      "<Thread Name=\"no-such-thread\"><Scheduling><Class>default</Class></Scheduling>"
      "</Thread></Threads></Domain></CycloneDDS>";
  EXPECT_EXIT(
      {
        alarm(20);
        Result<Participant> p = Participant::Create({7, bad});
        const bool named = !p.ok() && p.status().ToString().find(
                                          "refused the DDS configuration") != std::string::npos;
        std::fprintf(stderr, "%s\n", p.ok() ? "created" : p.status().ToString().c_str());
        std::_Exit(named ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "refused the DDS configuration");
}

TEST(DdsRoundTrip, AMissingConfigurationFileIsNamed) {
  Result<Participant> p = Participant::Create({7, "/nonexistent/cyclone.xml"});
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), ErrorCode::kNotFound);
  EXPECT_NE(p.status().ToString().find("/nonexistent/cyclone.xml does not exist"),
            std::string::npos)
      << p.status().ToString();
}

}  // namespace
}  // namespace cemrrl::idl
