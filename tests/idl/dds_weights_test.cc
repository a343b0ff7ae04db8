// PolicyWeights: transient-local keep-last 1 — a late-joining reader, in this or in
// another process, gets exactly the newest weights; a slow live reader sees only the newest.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>

#include "dds_test_util.h"

extern char** environ;

namespace cemrrl::idl {
namespace {

using testing::milliseconds;

constexpr size_t kParams = 25000;  // 3 x 25000 floats = 0.3 MB, the small end of §3

struct WeightsSide {
  Participant participant;
  Topic<PolicyWeightsMsg> topic;
};

WeightsSide MakeSide() {
  Participant p = testing::MakeParticipant();
  Result<Topic<PolicyWeightsMsg>> t = Topic<PolicyWeightsMsg>::Create(p);
  if (!t.ok()) std::abort();
  return WeightsSide{std::move(p), std::move(t).value()};
}

Writer<PolicyWeightsMsg> PublishVersions(WeightsSide& side, const std::string& run, int n) {
  Result<Writer<PolicyWeightsMsg>> w = Writer<PolicyWeightsMsg>::Create(
      side.participant, side.topic, run);
  if (!w.ok()) std::abort();
  const ExpectedLayout l = testing::MakeLayout(run);
  for (int v = 1; v <= n; ++v) {
    if (!w->Write(testing::MakeWeights(l, v, kParams)).ok()) std::abort();
  }
  return std::move(w).value();
}

// Late reader: exactly one sample, the newest, valid.
void ExpectNewestOnly(WeightsSide& side, const std::string& run, uint64_t newest) {
  Result<Reader<PolicyWeightsMsg>> r = Reader<PolicyWeightsMsg>::Create(
      side.participant, side.topic, run);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::vector<PolicyWeightsMsg> got = testing::TakeAtLeast(*r, 1, milliseconds(5000));
  // Anything else queued behind it would show up now.
  std::vector<PolicyWeightsMsg> more = testing::TakeAtLeast(*r, 1, milliseconds(200));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(more.empty());
  EXPECT_EQ(got[0].version, newest);
  Validator validator(testing::MakeLayout(run));
  EXPECT_TRUE(validator.Accept(got[0]));
}

// Run by the parent below in a child process (env set); alone it plays both sides.
TEST(DdsWeightsChild, LateReaderGetsNewest) {
  WeightsSide side = MakeSide();
  if (const char* run = std::getenv("CEMRRL_DDS_TEST_RUN")) {
    ExpectNewestOnly(side, run, std::strtoull(std::getenv("CEMRRL_DDS_TEST_VERSION"), nullptr, 10));
    return;
  }
  const std::string run = testing::UniqueRunId("w-inproc");
  Writer<PolicyWeightsMsg> writer = PublishVersions(side, run, 3);
  ExpectNewestOnly(side, run, 3);
}

TEST(DdsWeights, LateReaderInAnotherProcessGetsNewest) {
  const std::string run = testing::UniqueRunId("w-xproc");
  WeightsSide side = MakeSide();
  Writer<PolicyWeightsMsg> writer = PublishVersions(side, run, 4);

  const std::string domain = std::to_string(testing::TestDomain());
  setenv("CEMRRL_DDS_TEST_RUN", run.c_str(), 1);
  setenv("CEMRRL_DDS_TEST_DOMAIN", domain.c_str(), 1);
  setenv("CEMRRL_DDS_TEST_VERSION", "4", 1);
  std::string filter = "--gtest_filter=DdsWeightsChild.LateReaderGetsNewest";
  char exe[] = "/proc/self/exe";
  char* argv[] = {exe, filter.data(), nullptr};
  pid_t child = 0;
  ASSERT_EQ(posix_spawn(&child, exe, nullptr, nullptr, argv, environ), 0);
  unsetenv("CEMRRL_DDS_TEST_RUN");
  unsetenv("CEMRRL_DDS_TEST_DOMAIN");
  unsetenv("CEMRRL_DDS_TEST_VERSION");
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "child process failed to read the newest weights";
}

TEST(DdsWeights, SlowLiveReaderSeesOnlyTheNewest) {
  const std::string run = testing::UniqueRunId("w-live");
  WeightsSide side = MakeSide();
  Result<Reader<PolicyWeightsMsg>> r = Reader<PolicyWeightsMsg>::Create(
      side.participant, side.topic, run);
  ASSERT_TRUE(r.ok());
  Writer<PolicyWeightsMsg> writer = PublishVersions(side, run, 5);
  // All five have landed once the reader acknowledged them (reliable), so the take below
  // finds what a reader that was slow to look holds.
  ASSERT_TRUE(writer.WaitForReaders(1, milliseconds(5000)).ok());
  ASSERT_TRUE(writer.WaitForAcks(milliseconds(5000)).ok());
  std::vector<PolicyWeightsMsg> got = testing::TakeAtLeast(*r, 1, milliseconds(2000));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].version, 5u);
}

}  // namespace
}  // namespace cemrrl::idl
