// docs/architecture.md §2: a lock-step distributed run (1 actor process, 1 learner process with
// --role both, over DDS) and the in-process trainer with the same seed and config produce
// IDENTICAL episode returns. Both sides go through idl::ToEpisodeStatsMsg (the one place
// doubles become the transported floats), so the comparison is bit for bit; the
// transitions, trajectories (incl. beta) and weights cross DDS as exact float copies.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>

#include "cemrrl/idl/bridge.h"
#include "cemrrl/idl/endpoints.h"
#include "cemrrl/run/inproc.h"
#include "child_process.h"
#include "procs_test_util.h"

namespace cemrrl::testing {
namespace {

using std::chrono::milliseconds;
constexpr int kEpisodes = 30;

idl::Outcome ToIdl(sim::Outcome o) {
  switch (o) {
    case sim::Outcome::kSuccess: return idl::Outcome::kSuccess;
    case sim::Outcome::kCollision: return idl::Outcome::kCollision;
    case sim::Outcome::kTimeout: return idl::Outcome::kTimeout;
    case sim::Outcome::kRunning: break;
  }
  return idl::Outcome::kRunning;
}

std::vector<idl::EpisodeStatsMsg> RunInProcess(const proto::RunConfig& config,
                                               const std::string& run_id) {
  Result<std::unique_ptr<run::InProcessTrainer>> trainer =
      run::InProcessTrainer::Create(config);
  EXPECT_TRUE(trainer.ok()) << trainer.status().ToString();
  std::vector<idl::EpisodeStatsMsg> out;
  if (!trainer.ok()) return out;
  (*trainer)->Run(kEpisodes, [&](const learner::EpisodeReport& r) {
    idl::EpisodeSummary s;
    s.episode = static_cast<uint64_t>(r.episode);
    s.outcome = ToIdl(r.outcome);
    s.steps = static_cast<uint32_t>(r.steps);
    s.nav_time = r.nav_time;
    s.afe = r.afe;
    for (int i = 0; i < nn::kRobots; ++i) s.ext_return[i] = r.ext_return[i];
    s.policy_version = static_cast<uint64_t>(r.policy_version);
    out.push_back(idl::ToEpisodeStatsMsg(run_id, s));
  });
  return out;
}

uint32_t Bits(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof(b));
  return b;
}

// `algorithm` is set on top of the smoke config ("" keeps its CEMRRL).
void ExpectLockstepEqualsInProcess(const std::string& algorithm, int salt) {
  const std::string run_id = UniqueRunId("equiv" + algorithm);
  const int domain = UniqueDomain(salt);
  const auto logs = LogDir("equiv" + algorithm);
  // Checkpoints beside the logs: not in the shared working folder of the other tests.
  std::vector<std::string> sets = {
      "train.checkpoint_dir=" + (logs / "checkpoints").string(),
      "train.episodes=" + std::to_string(kEpisodes), "distributed.lockstep=true",
      "distributed.domain_id=" + std::to_string(domain),
      "distributed.cyclone_config=" + LoopbackXml()};
  if (!algorithm.empty()) sets.push_back("algorithm=" + algorithm);
  Result<proto::RunConfig> config = idl::LoadConfig(SmokeConfig(), sets);
  ASSERT_TRUE(config.ok()) << config.status().ToString();

  // The monitor side: episode stats of the distributed run, reader up before the actor.
  Result<idl::Participant> p = idl::Participant::Create(
      {static_cast<uint32_t>(domain), LoopbackXml()});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  auto topic = idl::Topic<idl::EpisodeStatsMsg>::Create(*p);
  ASSERT_TRUE(topic.ok());
  auto reader = idl::Reader<idl::EpisodeStatsMsg>::Create(*p, *topic, run_id);
  ASSERT_TRUE(reader.ok());

  ChildProcess learner(CemrrlArgs("learner", sets, {"--role", "both", "--run-id", run_id}),
                       (logs / "learner.log").string());
  ChildProcess actor(CemrrlArgs("actor", sets, {"--actor-id", "0", "--run-id", run_id}),
                     (logs / "actor.log").string());

  // Meanwhile, the reference: the same config in one process.
  const std::vector<idl::EpisodeStatsMsg> expected = RunInProcess(*config, run_id);
  ASSERT_EQ(expected.size(), static_cast<size_t>(kEpisodes));

  std::vector<idl::EpisodeStatsMsg> got, batch;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(40);
  while (got.size() < expected.size() && std::chrono::steady_clock::now() < deadline) {
    ASSERT_TRUE(reader->Take(&batch, 64, milliseconds(200)).ok());
    got.insert(got.end(), batch.begin(), batch.end());
  }
  ASSERT_EQ(got.size(), expected.size()) << "logs in " << logs;
  EXPECT_EQ(actor.Wait(milliseconds(10000)), std::optional<int>(0)) << "logs in " << logs;
  EXPECT_EQ(learner.Wait(milliseconds(10000)), std::optional<int>(0)) << "logs in " << logs;

  for (size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE("episode " + std::to_string(i));
    const idl::EpisodeStatsMsg& e = expected[i];
    const idl::EpisodeStatsMsg& g = got[i];
    EXPECT_EQ(g.episode_id, e.episode_id);
    EXPECT_EQ(g.policy_version, e.policy_version);
    EXPECT_EQ(g.steps, e.steps);
    EXPECT_EQ(g.outcome, e.outcome);
    EXPECT_EQ(Bits(g.return_ext), Bits(e.return_ext)) << g.return_ext << " vs " << e.return_ext;
    EXPECT_EQ(Bits(g.afe), Bits(e.afe));
    EXPECT_EQ(Bits(g.nav_time), Bits(e.nav_time));
  }
  // The comparison means something only if learning changed the policy along the way.
  EXPECT_GE(expected.back().policy_version, static_cast<uint64_t>(kEpisodes - 2));
  bool returns_vary = false;
  for (const idl::EpisodeStatsMsg& e : expected) returns_vary |= e.return_ext != expected[0].return_ext;
  EXPECT_TRUE(returns_vary);
}

TEST(ProcsEquivalence, LockstepDistributedRunEqualsInProcessRun) {
  ExpectLockstepEqualsInProcess("", 1);
}

// MR-Att-RL's epsilon follows the policy version on both sides, so its exploration draws
// match too.
TEST(ProcsEquivalence, LockstepDistributedMrAttRlEqualsInProcessRun) {
  ExpectLockstepEqualsInProcess("MR_ATT_RL", 2);
}

}  // namespace
}  // namespace cemrrl::testing
