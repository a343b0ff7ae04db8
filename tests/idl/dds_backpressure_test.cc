// Reliable keep-all with resource limits: a reader that does not take makes the writer
// block and then time out (kUnavailable) instead of dropping; once the reader drains,
// every sample whose write succeeded arrives, in order, and writing resumes.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

#include "dds_test_util.h"

extern char** environ;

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

EndpointOptions ReaderOptions() {
  EndpointOptions opts;
  opts.max_samples = kReaderDepth;
  return opts;
}

EndpointOptions WriterOptions() {
  EndpointOptions opts;
  opts.max_samples = kReaderDepth;
  opts.max_blocking = milliseconds(200);
  return opts;
}

// The writer side's checks on the blocking write. In one process the reader's depth
// bounds what is accepted; across processes Cyclone's receive-side buffering holds more
// before acknowledgements stop: ~180 transitions on an idle machine, 638 once with both
// cores busy with trainings. So that case writes up to 5,000 and bounds the accepted at
// 2,000: a writer that never blocks, or blocks only when a buffer the size of the run
// fills, still fails.
void ExpectBlockedThenTimedOut(int written, const Status& status, milliseconds failed_after,
                               int max_accepted = 4 * kReaderDepth) {
  EXPECT_FALSE(status.ok()) << "the writes never blocked on a reader of depth 8";
  EXPECT_EQ(status.code(), ErrorCode::kUnavailable) << status.ToString();
  EXPECT_GE(written, kReaderDepth);
  EXPECT_LE(written, max_accepted);
  EXPECT_GE(failed_after, milliseconds(150));  // it blocked for max_blocking first
}

void CheckBackPressure(Participant& writer_side, Participant& reader_side) {
  const std::string run = testing::UniqueRunId("bp");
  const ExpectedLayout l = testing::MakeLayout(run);
  Result<Topic<TransitionMsg>> tw = Topic<TransitionMsg>::Create(writer_side);
  Result<Topic<TransitionMsg>> tr = Topic<TransitionMsg>::Create(reader_side);
  ASSERT_TRUE(tw.ok() && tr.ok());
  const EndpointOptions reader_opts = ReaderOptions();
  const EndpointOptions writer_opts = WriterOptions();
  Result<Reader<TransitionMsg>> reader =
      Reader<TransitionMsg>::Create(reader_side, *tr, run, reader_opts);
  Result<Writer<TransitionMsg>> writer =
      Writer<TransitionMsg>::Create(writer_side, *tw, run, writer_opts);
  ASSERT_TRUE(reader.ok() && writer.ok());
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(2000)).ok());

  milliseconds failed_after{0};
  auto [written, status] = WriteUntilBlocked(*writer, l, 1000, &failed_after);
  ExpectBlockedThenTimedOut(written, status, failed_after);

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

// Child: a reader of depth 8 that takes nothing until the parent writes the number of
// accepted samples on stdin, then must receive exactly those, in order.
TEST(DdsBackPressureChild, SlowReaderGetsEverythingAccepted) {
  const char* run = std::getenv("CEMRRL_DDS_TEST_RUN");
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  if (run == nullptr) {  // alone: the in-process case with a second participant
    Participant q = testing::MakeParticipant();
    CheckBackPressure(q, p);
    return;
  }
  Result<Reader<TransitionMsg>> reader =
      Reader<TransitionMsg>::Create(p, *topic, run, ReaderOptions());
  ASSERT_TRUE(reader.ok());
  int written = -1;
  ASSERT_EQ(std::scanf("%d", &written), 1);
  std::vector<TransitionMsg> got = testing::TakeAtLeast(*reader, written, milliseconds(10000));
  ASSERT_EQ(static_cast<int>(got.size()), written);
  for (int i = 0; i < written; ++i) EXPECT_EQ(got[i].step.t, static_cast<uint32_t>(i));
}

TEST(DdsBackPressure, ReaderInAnotherProcessBlocksWriterInsteadOfDropping) {
  const std::string run = testing::UniqueRunId("bp-x");
  const ExpectedLayout l = testing::MakeLayout(run);
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  Result<Writer<TransitionMsg>> writer =
      Writer<TransitionMsg>::Create(p, *topic, run, WriterOptions());
  ASSERT_TRUE(writer.ok());

  int to_child[2];
  ASSERT_EQ(pipe(to_child), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, to_child[0], STDIN_FILENO);
  posix_spawn_file_actions_addclose(&actions, to_child[1]);
  setenv("CEMRRL_DDS_TEST_RUN", run.c_str(), 1);
  setenv("CEMRRL_DDS_TEST_DOMAIN", std::to_string(testing::TestDomain()).c_str(), 1);
  std::string filter = "--gtest_filter=DdsBackPressureChild.SlowReaderGetsEverythingAccepted";
  char exe[] = "/proc/self/exe";
  char* argv[] = {exe, filter.data(), nullptr};
  pid_t child = 0;
  ASSERT_EQ(posix_spawn(&child, exe, &actions, nullptr, argv, environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  unsetenv("CEMRRL_DDS_TEST_RUN");
  unsetenv("CEMRRL_DDS_TEST_DOMAIN");
  close(to_child[0]);

  Status matched = writer->WaitForReaders(1, milliseconds(10000));
  milliseconds failed_after{0};
  int written = 0;
  Status status;
  if (matched.ok()) std::tie(written, status) = WriteUntilBlocked(*writer, l, 5000, &failed_after);
  const std::string count = std::to_string(written) + "\n";
  EXPECT_EQ(write(to_child[1], count.data(), count.size()), static_cast<ssize_t>(count.size()));
  close(to_child[1]);
  int exit_status = 0;
  ASSERT_EQ(waitpid(child, &exit_status, 0), child);
  ASSERT_TRUE(matched.ok()) << matched.ToString();
  ExpectBlockedThenTimedOut(written, status, failed_after, /*max_accepted=*/2000);
  ASSERT_TRUE(WIFEXITED(exit_status));
  EXPECT_EQ(WEXITSTATUS(exit_status), 0) << "the slow reader lost or reordered samples";
}

}  // namespace
}  // namespace cemrrl::idl
