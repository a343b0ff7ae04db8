// Opt-in write batching (EndpointOptions::batch_writes + Writer::Flush) and reader
// coalescing: every sample arrives, in order, across processes; writers that did not
// ask for batching still send each write at once although batching is process-wide.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>

#include "dds_test_util.h"

extern char** environ;

namespace cemrrl::idl {
namespace {

using testing::milliseconds;

constexpr uint32_t kSamples = 300;

// Child side (or, without the environment, an in-process reader of a local writer).
void ReadAllInOrder(const std::string& run, uint32_t count, uint32_t env_id) {
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  EndpointOptions opts;
  opts.coalesce = std::chrono::microseconds(500);
  Result<Reader<TransitionMsg>> reader = Reader<TransitionMsg>::Create(p, *topic, run, opts);
  ASSERT_TRUE(reader.ok());
  std::vector<TransitionMsg> got = testing::TakeAtLeast(*reader, count, milliseconds(10000));
  ASSERT_EQ(got.size(), count);
  for (uint32_t i = 0; i < count; ++i) {
    EXPECT_EQ(got[i].step.t, i);
    EXPECT_EQ(got[i].env_id, env_id);
  }
}

TEST(DdsBatchingChild, ReadsEverySampleInOrder) {
  if (const char* run = std::getenv("CEMRRL_DDS_TEST_RUN")) {
    ReadAllInOrder(run, kSamples, std::atoi(std::getenv("CEMRRL_DDS_TEST_ENV")));
    return;
  }
  // Alone: a batching writer and a coalescing reader in one process.
  const std::string run = testing::UniqueRunId("batch-local");
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  EndpointOptions opts;
  opts.batch_writes = true;
  Result<Writer<TransitionMsg>> writer = Writer<TransitionMsg>::Create(p, *topic, run, opts);
  ASSERT_TRUE(writer.ok());
  std::thread reader([&] { ReadAllInOrder(run, kSamples, 5); });
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(5000)).ok());
  const ExpectedLayout l = testing::MakeLayout(run);
  for (uint32_t t = 0; t < kSamples; ++t) {
    ASSERT_TRUE(writer->Write(testing::MakeTransition(l, t)).ok());
    if (t % 16 == 15) writer->Flush();
  }
  writer->Flush();
  reader.join();
}

// Spawns this binary as the child reader of `run`, expecting env id `env`.
pid_t SpawnReader(const std::string& run, uint32_t env) {
  setenv("CEMRRL_DDS_TEST_RUN", run.c_str(), 1);
  setenv("CEMRRL_DDS_TEST_ENV", std::to_string(env).c_str(), 1);
  setenv("CEMRRL_DDS_TEST_DOMAIN", std::to_string(testing::TestDomain()).c_str(), 1);
  std::string filter = "--gtest_filter=DdsBatchingChild.ReadsEverySampleInOrder";
  char exe[] = "/proc/self/exe";
  char* argv[] = {exe, filter.data(), nullptr};
  pid_t child = 0;
  if (posix_spawn(&child, exe, nullptr, nullptr, argv, environ) != 0) return -1;
  unsetenv("CEMRRL_DDS_TEST_RUN");
  unsetenv("CEMRRL_DDS_TEST_ENV");
  unsetenv("CEMRRL_DDS_TEST_DOMAIN");
  return child;
}

int ExitCode(pid_t child) {
  int status = 0;
  if (waitpid(child, &status, 0) != child || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST(DdsBatching, BatchedAndPlainWritersBothDeliverToAnotherProcess) {
  const std::string run_batched = testing::UniqueRunId("batch-x");
  const std::string run_plain = testing::UniqueRunId("plain-x");
  Participant p = testing::MakeParticipant();
  Result<Topic<TransitionMsg>> topic = Topic<TransitionMsg>::Create(p);
  ASSERT_TRUE(topic.ok());
  EndpointOptions batched;
  batched.batch_writes = true;
  Result<Writer<TransitionMsg>> wb = Writer<TransitionMsg>::Create(p, *topic, run_batched, batched);
  Result<Writer<TransitionMsg>> wp = Writer<TransitionMsg>::Create(p, *topic, run_plain);
  ASSERT_TRUE(wb.ok() && wp.ok());
  const pid_t child_b = SpawnReader(run_batched, 5);
  const pid_t child_p = SpawnReader(run_plain, 7);
  ASSERT_GT(child_b, 0);
  ASSERT_GT(child_p, 0);
  ASSERT_TRUE(wb->WaitForReaders(1, milliseconds(10000)).ok());
  ASSERT_TRUE(wp->WaitForReaders(1, milliseconds(10000)).ok());
  ExpectedLayout lb = testing::MakeLayout(run_batched);
  ExpectedLayout lp = testing::MakeLayout(run_plain);
  for (uint32_t t = 0; t < kSamples; ++t) {
    ASSERT_TRUE(wb->Write(testing::MakeTransition(lb, t)).ok());
    if (t % 16 == 15) wb->Flush();
    TransitionMsg plain = testing::MakeTransition(lp, t);
    plain.env_id = 7;
    ASSERT_TRUE(wp->Write(plain).ok());  // never flushed explicitly
  }
  wb->Flush();
  EXPECT_EQ(ExitCode(child_b), 0) << "batched writer: child missed or reordered samples";
  EXPECT_EQ(ExitCode(child_p), 0) << "plain writer: child missed or reordered samples";
}

}  // namespace
}  // namespace cemrrl::idl
