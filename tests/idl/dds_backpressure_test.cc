// Reliable keep-all with resource limits: a reader that does not take makes the writer
// block and then time out (kUnavailable) instead of dropping; once the reader drains,
// every sample whose write succeeded arrives, in order, and writing resumes.
#include <gtest/gtest.h>

#include "dds_test_util.h"

namespace cemrrl::idl {
namespace {

using testing::milliseconds;

constexpr int kReaderDepth = 8;

// Writes until a write fails; returns how many succeeded and the failing Status.
std::pair<int, Status> WriteUntilBlocked(Writer<TransitionMsg>& writer, const ExpectedLayout& l,
                                         int limit, milliseconds* failed_after) {
  for (int i = 0; i < limit; ++i) {
    const auto start = std::chrono::steady_clock::now();
    Status s = writer.Write(testing::MakeTransition(l, static_cast<uint32_t>(i)));
    if (!s.ok()) {
      *failed_after = std::chrono::duration_cast<milliseconds>(
          std::chrono::steady_clock::now() - start);
      return {i, s};
    }
  }
  return {limit, OkStatus()};
}

void CheckBackPressure(Participant& writer_side, Participant& reader_side) {
  const std::string run = testing::UniqueRunId("bp");
  const ExpectedLayout l = testing::MakeLayout(run);
  Result<Topic<TransitionMsg>> tw = Topic<TransitionMsg>::Create(writer_side);
  Result<Topic<TransitionMsg>> tr = Topic<TransitionMsg>::Create(reader_side);
  ASSERT_TRUE(tw.ok() && tr.ok());
  EndpointOptions reader_opts;
  reader_opts.max_samples = kReaderDepth;
  EndpointOptions writer_opts;
  writer_opts.max_samples = kReaderDepth;
  writer_opts.max_blocking = milliseconds(200);
  Result<Reader<TransitionMsg>> reader =
      Reader<TransitionMsg>::Create(reader_side, *tr, run, reader_opts);
  Result<Writer<TransitionMsg>> writer =
      Writer<TransitionMsg>::Create(writer_side, *tw, run, writer_opts);
  ASSERT_TRUE(reader.ok() && writer.ok());
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());

  milliseconds failed_after{0};
  auto [written, status] = WriteUntilBlocked(*writer, l, 1000, &failed_after);
  EXPECT_FALSE(status.ok()) << "1000 writes never blocked on a reader of depth 8";
  EXPECT_EQ(status.code(), ErrorCode::kUnavailable) << status.ToString();
  EXPECT_GE(written, kReaderDepth);
  EXPECT_LE(written, 4 * kReaderDepth);
  EXPECT_GE(failed_after, milliseconds(150));  // it blocked for max_blocking first

  // Nothing that was accepted is lost; it arrives in order once the reader takes.
  std::vector<TransitionMsg> got = testing::TakeAtLeast(*reader, written, milliseconds(5000));
  ASSERT_EQ(static_cast<int>(got.size()), written);
  for (int i = 0; i < written; ++i) EXPECT_EQ(got[i].step.t, static_cast<uint32_t>(i));
  EXPECT_TRUE(writer->Write(testing::MakeTransition(l, 999)).ok());
}

TEST(DdsBackPressure, LocalReaderBlocksWriterInsteadOfDropping) {
  Participant p = testing::MakeParticipant();
  CheckBackPressure(p, p);
}

TEST(DdsBackPressure, SecondParticipantBlocksWriterInsteadOfDropping) {
  Participant p = testing::MakeParticipant();
  Participant q = testing::MakeParticipant();
  CheckBackPressure(p, q);
}

}  // namespace
}  // namespace cemrrl::idl
