// The run id is the DDS partition: two runs on one domain never see each other's data.
#include <gtest/gtest.h>

#include "dds_test_util.h"

namespace cemrrl::idl {
namespace {

using testing::milliseconds;

TEST(DdsPartition, TwoRunsOnOneDomainDoNotMix) {
  const std::string run_a = testing::UniqueRunId("part-a");
  const std::string run_b = testing::UniqueRunId("part-b");
  Participant p = testing::MakeParticipant();
  Participant q = testing::MakeParticipant();  // a second "process" on the same domain
  Result<Topic<TransitionMsg>> tp = Topic<TransitionMsg>::Create(p);
  Result<Topic<TransitionMsg>> tq = Topic<TransitionMsg>::Create(q);
  ASSERT_TRUE(tp.ok() && tq.ok());
  Result<Writer<TransitionMsg>> writer_a = Writer<TransitionMsg>::Create(p, *tp, run_a);
  Result<Writer<TransitionMsg>> writer_b = Writer<TransitionMsg>::Create(p, *tp, run_b);
  Result<Reader<TransitionMsg>> reader_a = Reader<TransitionMsg>::Create(q, *tq, run_a);
  Result<Reader<TransitionMsg>> reader_b = Reader<TransitionMsg>::Create(q, *tq, run_b);
  ASSERT_TRUE(writer_a.ok() && writer_b.ok() && reader_a.ok() && reader_b.ok());
  ASSERT_TRUE(writer_a->WaitForReaders(1, milliseconds(2000)).ok());
  ASSERT_TRUE(writer_b->WaitForReaders(1, milliseconds(2000)).ok());
  // Each writer matches exactly its own run's reader.
  EXPECT_EQ(*writer_a->MatchedReaders(), 1);
  EXPECT_EQ(*reader_b->MatchedWriters(), 1);

  const ExpectedLayout la = testing::MakeLayout(run_a);
  const ExpectedLayout lb = testing::MakeLayout(run_b);
  for (uint32_t t = 0; t < 5; ++t) ASSERT_TRUE(writer_a->Write(testing::MakeTransition(la, t)).ok());
  for (uint32_t t = 0; t < 3; ++t) ASSERT_TRUE(writer_b->Write(testing::MakeTransition(lb, t)).ok());

  std::vector<TransitionMsg> got_a = testing::TakeAtLeast(*reader_a, 6, milliseconds(500));
  std::vector<TransitionMsg> got_b = testing::TakeAtLeast(*reader_b, 4, milliseconds(500));
  ASSERT_EQ(got_a.size(), 5u);  // asked for one more than sent: nothing extra arrives
  ASSERT_EQ(got_b.size(), 3u);
  for (const TransitionMsg& m : got_a) EXPECT_EQ(m.run_id, run_a);
  for (const TransitionMsg& m : got_b) EXPECT_EQ(m.run_id, run_b);
}

TEST(DdsPartition, LateWeightsDoNotLeakAcrossRuns) {
  const std::string run_a = testing::UniqueRunId("part-wa");
  const std::string run_b = testing::UniqueRunId("part-wb");
  Participant p = testing::MakeParticipant();
  Result<Topic<PolicyWeightsMsg>> topic = Topic<PolicyWeightsMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  Result<Writer<PolicyWeightsMsg>> writer = Writer<PolicyWeightsMsg>::Create(p, *topic, run_a);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer->Write(testing::MakeWeights(testing::MakeLayout(run_a), 1)).ok());
  // A transient-local reader of another run must not be served run A's history.
  Result<Reader<PolicyWeightsMsg>> other = Reader<PolicyWeightsMsg>::Create(p, *topic, run_b);
  Result<Reader<PolicyWeightsMsg>> same = Reader<PolicyWeightsMsg>::Create(p, *topic, run_a);
  ASSERT_TRUE(other.ok() && same.ok());
  EXPECT_EQ(testing::TakeAtLeast(*same, 1, milliseconds(2000)).size(), 1u);
  EXPECT_TRUE(testing::TakeAtLeast(*other, 1, milliseconds(300)).empty());
}

}  // namespace
}  // namespace cemrrl::idl
