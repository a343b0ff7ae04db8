// A learner process (--role intrinsic) fed malformed samples on cemrrl/transition — NaN,
// wrong dimensions, a foreign run id — and an episode with a missing step: it rejects and
// counts each in cemrrl/status, keeps running, still scores a good episode, and exits 0 on
// SIGTERM.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <limits>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/learner/options.h"
#include "child_process.h"
#include "procs_test_util.h"

namespace cemrrl::testing {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

idl::TransitionMsg MakeStep(const std::string& run_id, const learner::Dims& dims, uint64_t episode,
                            uint32_t t, bool last) {
  idl::TransitionMsg m;
  m.run_id = run_id;
  m.episode_id = episode;
  m.step.t = t;
  m.step.obs.assign(3 * dims.obs_dim, 0.1f * static_cast<float>(t + 1));
  m.step.joint_obs.assign(dims.joint_dim, 0.2f * static_cast<float>(t));
  m.step.next_joint_obs.assign(dims.joint_dim, 0.2f * static_cast<float>(t + 1));
  m.step.action.assign(6, 0.5f);
  m.step.log_prob.assign(3, -1.0f);
  m.step.reward_ext.assign(3, 0.0f);
  m.step.terminated = last;
  if (last) {
    m.step.outcome = idl::Outcome::kCollision;
    m.step.next_obs.assign(3 * dims.obs_dim, 0.3f);
  }
  return m;
}

TEST(ProcsMalformed, BadTransitionsAreCountedAndTheLearnerLives) {
  const std::string run_id = UniqueRunId("malformed");
  const int domain = UniqueDomain(2);
  const std::vector<std::string> sets = {"distributed.domain_id=" + std::to_string(domain),
                                         "distributed.cyclone_config=" + LoopbackXml()};
  Result<proto::RunConfig> config = idl::LoadConfig(SmokeConfig(), sets);
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  Result<learner::TrainOptions> options = learner::MakeTrainOptions(*config);
  ASSERT_TRUE(options.ok());
  const learner::Dims dims = options->dims;

  Result<idl::Participant> p =
      idl::Participant::Create({static_cast<uint32_t>(domain), LoopbackXml()});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  auto tt = idl::Topic<idl::TransitionMsg>::Create(*p);
  auto jt = idl::Topic<idl::TrajectoryMsg>::Create(*p);
  auto st = idl::Topic<idl::StatusMsg>::Create(*p);
  ASSERT_TRUE(tt.ok() && jt.ok() && st.ok());
  auto writer = idl::Writer<idl::TransitionMsg>::Create(*p, *tt, run_id);
  auto trajectories = idl::Reader<idl::TrajectoryMsg>::Create(*p, *jt, run_id);
  auto status = idl::Reader<idl::StatusMsg>::Create(*p, *st, run_id);
  ASSERT_TRUE(writer.ok() && trajectories.ok() && status.ok());

  const auto logs = LogDir("malformed");
  ChildProcess learner(CemrrlArgs("learner", sets, {"--role", "intrinsic", "--run-id", run_id,
                                                    "--episodes", "0"}),
                       (logs / "learner.log").string());
  ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(20000)).ok()) << "logs in " << logs;

  idl::TransitionMsg nan = MakeStep(run_id, dims, 0, 0, false);
  nan.step.obs[3] = std::numeric_limits<float>::quiet_NaN();
  idl::TransitionMsg dims_bad = MakeStep(run_id, dims, 0, 0, false);
  dims_bad.step.joint_obs.pop_back();
  idl::TransitionMsg foreign = MakeStep(run_id, dims, 0, 0, false);
  foreign.run_id = "someone-else";
  for (const idl::TransitionMsg* m : {&nan, &dims_bad, &foreign}) ASSERT_TRUE(writer->Write(*m).ok());
  // Episode 1 loses its step 1; episode 2 is whole (3 steps) and must be scored.
  ASSERT_TRUE(writer->Write(MakeStep(run_id, dims, 1, 0, false)).ok());
  ASSERT_TRUE(writer->Write(MakeStep(run_id, dims, 1, 2, true)).ok());
  for (uint32_t t = 0; t < 3; ++t) ASSERT_TRUE(writer->Write(MakeStep(run_id, dims, 2, t, t == 2)).ok());

  std::vector<idl::TrajectoryMsg> scored, tb;
  std::optional<idl::StatusMsg> last;
  std::vector<idl::StatusMsg> sb;
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  auto done = [&] {
    return !scored.empty() && last && last->rejects.total() == 3 && last->episodes == 1 &&
           last->dropped_episodes == 1;
  };
  while (!done() && Clock::now() < deadline) {
    ASSERT_TRUE(trajectories->Take(&tb, 8, milliseconds(50)).ok());
    scored.insert(scored.end(), tb.begin(), tb.end());
    ASSERT_TRUE(status->Take(&sb, 8, milliseconds(50)).ok());
    for (const idl::StatusMsg& s : sb) {
      if (s.role == "learner-intrinsic") last = s;
    }
  }
  ASSERT_TRUE(last.has_value()) << "no status from the learner; logs in " << logs;
  using idl::RejectCause;
  EXPECT_EQ(last->rejects.by_cause[static_cast<int>(RejectCause::kNonFinite)], 1u);
  EXPECT_EQ(last->rejects.by_cause[static_cast<int>(RejectCause::kDims)], 1u);
  EXPECT_EQ(last->rejects.by_cause[static_cast<int>(RejectCause::kRunId)], 1u);
  EXPECT_EQ(last->dropped_episodes, 1u);
  EXPECT_EQ(last->episodes, 1u);
  EXPECT_EQ(last->steps, 3u);  // only the whole episode reached the IntrinsicLearner
  ASSERT_EQ(scored.size(), 1u);
  EXPECT_EQ(scored[0].episode_id, 2u);
  ASSERT_EQ(scored[0].r_int.size(), 3u);
  for (float r : scored[0].r_int) EXPECT_TRUE(std::isfinite(r));

  EXPECT_TRUE(learner.running()) << "logs in " << logs;
  learner.Signal(SIGTERM);
  EXPECT_EQ(learner.Wait(milliseconds(5000)), std::optional<int>(0)) << "logs in " << logs;
}

}  // namespace
}  // namespace cemrrl::testing
