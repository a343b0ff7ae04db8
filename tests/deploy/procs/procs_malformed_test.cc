// A learner process (--role intrinsic) fed malformed samples on cemrrl/transition — NaN,
// wrong dimensions, a foreign run id, stream ids outside the run's range — and an episode
// with a missing step: it rejects and counts each in cemrrl/status, keeps running, still
// scores a good episode, and exits 0 on SIGTERM.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <limits>
#include <sstream>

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

// One learner process (--role intrinsic) on its own domain and run id, with a transition
// writer and trajectory / status readers on loopback, as both tests need it.
struct LearnerRig {
  std::string run_id;
  std::vector<std::string> sets;
  learner::TrainOptions options;
  std::optional<idl::Participant> participant;
  std::optional<idl::Topic<idl::TransitionMsg>> transition_topic;
  std::optional<idl::Topic<idl::TrajectoryMsg>> trajectory_topic;
  std::optional<idl::Topic<idl::StatusMsg>> status_topic;
  std::optional<idl::Writer<idl::TransitionMsg>> writer;
  std::optional<idl::Reader<idl::TrajectoryMsg>> trajectories;
  std::optional<idl::Reader<idl::StatusMsg>> status;
  std::filesystem::path logs;
  std::unique_ptr<ChildProcess> learner;
  std::vector<idl::TrajectoryMsg> scored;
  std::optional<idl::StatusMsg> last;

  // ASSERTs inside: callers check HasFatalFailure().
  void Start(const std::string& name, int domain_slot) {
    run_id = UniqueRunId(name);
    const int domain = UniqueDomain(domain_slot);
    sets = {"distributed.domain_id=" + std::to_string(domain),
            "distributed.cyclone_config=" + LoopbackXml()};
    Result<proto::RunConfig> config = idl::LoadConfig(SmokeConfig(), sets);
    ASSERT_TRUE(config.ok()) << config.status().ToString();
    Result<learner::TrainOptions> o = learner::MakeTrainOptions(*config);
    ASSERT_TRUE(o.ok());
    options = *o;
    Result<idl::Participant> p =
        idl::Participant::Create({static_cast<uint32_t>(domain), LoopbackXml()});
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    participant.emplace(std::move(p).value());
    auto tt = idl::Topic<idl::TransitionMsg>::Create(*participant);
    auto jt = idl::Topic<idl::TrajectoryMsg>::Create(*participant);
    auto st = idl::Topic<idl::StatusMsg>::Create(*participant);
    ASSERT_TRUE(tt.ok() && jt.ok() && st.ok());
    transition_topic.emplace(std::move(tt).value());
    trajectory_topic.emplace(std::move(jt).value());
    status_topic.emplace(std::move(st).value());
    auto w = idl::Writer<idl::TransitionMsg>::Create(*participant, *transition_topic, run_id);
    auto tr = idl::Reader<idl::TrajectoryMsg>::Create(*participant, *trajectory_topic, run_id);
    auto sr = idl::Reader<idl::StatusMsg>::Create(*participant, *status_topic, run_id);
    ASSERT_TRUE(w.ok() && tr.ok() && sr.ok());
    writer.emplace(std::move(w).value());
    trajectories.emplace(std::move(tr).value());
    status.emplace(std::move(sr).value());
    logs = LogDir(name);
    learner = std::make_unique<ChildProcess>(
        CemrrlArgs("learner", sets, {"--role", "intrinsic", "--run-id", run_id, "--until-stopped"}),
        (logs / "learner.log").string());
    ASSERT_TRUE(writer->WaitForReaders(1, milliseconds(20000)).ok()) << "logs in " << logs;
  }

  // Gathers scored trajectories and the learner's newest status until done() or deadline.
  void Collect(const std::function<bool()>& done, Clock::time_point deadline) {
    std::vector<idl::TrajectoryMsg> tb;
    std::vector<idl::StatusMsg> sb;
    while (!done() && Clock::now() < deadline) {
      ASSERT_TRUE(trajectories->Take(&tb, 8, milliseconds(50)).ok());
      scored.insert(scored.end(), tb.begin(), tb.end());
      ASSERT_TRUE(status->Take(&sb, 8, milliseconds(50)).ok());
      for (const idl::StatusMsg& s : sb) {
        if (s.role == "learner-intrinsic") last = s;
      }
    }
    ASSERT_TRUE(last.has_value()) << "no status from the learner; logs in " << logs;
  }

  // The learner is still alive and exits 0 on SIGTERM.
  void Stop() {
    EXPECT_TRUE(learner->running()) << "logs in " << logs;
    learner->Signal(SIGTERM);
    EXPECT_EQ(learner->Wait(milliseconds(5000)), std::optional<int>(0)) << "logs in " << logs;
  }
};

TEST(ProcsMalformed, BadTransitionsAreCountedAndTheLearnerLives) {
  LearnerRig rig;
  rig.Start("malformed", 2);
  if (HasFatalFailure()) return;
  const std::string& run_id = rig.run_id;
  const learner::Dims dims = rig.options.dims;
  auto& writer = rig.writer;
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

  const auto& scored = rig.scored;
  const auto& last = rig.last;
  rig.Collect([&] {
    return !scored.empty() && last && last->rejects.total() == 3 && last->episodes == 1 &&
           last->dropped_episodes == 1;
  }, Clock::now() + std::chrono::seconds(20));
  if (HasFatalFailure()) return;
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
  rig.Stop();
}

std::string ReadLog(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes m, retrying while the learner's keep-all queue is full (back-pressure, not loss).
bool WriteBlocking(idl::Writer<idl::TransitionMsg>& w, const idl::TransitionMsg& m,
                   Clock::time_point deadline) {
  Status st = w.Write(m);
  while (!st.ok() && st.code() == ErrorCode::kUnavailable && Clock::now() < deadline) {
    st = w.Write(m);
  }
  return st.ok();
}

// A flood with a new (actor_id, env_id) per sample, a step index past the episode limit and
// a reward beyond the bound: the learner (smoke: 1 actor x 1 env) refuses every one as out
// of range (status rejects, cause other) before its episode assembler keeps state for it,
// and still scores the good episode behind them.
TEST(ProcsMalformed, AFloodOfStreamIdsIsRefusedAndCountedAsRejected) {
  LearnerRig rig;
  rig.Start("flood", 3);
  if (HasFatalFailure()) return;
  const std::string& run_id = rig.run_id;
  const learner::Dims dims = rig.options.dims;
  const uint32_t max_steps = static_cast<uint32_t>(rig.options.world.max_steps);
  auto& writer = rig.writer;
  const auto& logs = rig.logs;

  // Bounded in count and time: 3000 small samples, 30 s at most for the whole test.
  constexpr uint32_t kActorFlood = 2000, kEnvFlood = 1000;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  idl::TransitionMsg m = MakeStep(run_id, dims, 7, 0, false);
  for (uint32_t i = 0; i < kActorFlood; ++i) {
    m.actor_id = 1 + i;  // a new stream every sample, all beyond num_actors = 1
    m.episode_id = i;
    ASSERT_TRUE(WriteBlocking(*writer, m, deadline)) << "logs in " << logs;
  }
  m.actor_id = 0;
  for (uint32_t i = 0; i < kEnvFlood; ++i) {
    m.env_id = 1 + i * 7919;  // beyond envs_per_actor = 1
    ASSERT_TRUE(WriteBlocking(*writer, m, deadline)) << "logs in " << logs;
  }
  idl::TransitionMsg late = MakeStep(run_id, dims, 8, max_steps, false);  // t past the limit
  ASSERT_TRUE(WriteBlocking(*writer, late, deadline));
  idl::TransitionMsg loud = MakeStep(run_id, dims, 8, 0, false);
  loud.step.reward_ext[1] = 1e7f;
  ASSERT_TRUE(WriteBlocking(*writer, loud, deadline));
  for (uint32_t t = 0; t < 3; ++t) {
    ASSERT_TRUE(WriteBlocking(*writer, MakeStep(run_id, dims, 9, t, t == 2), deadline));
  }
  const uint64_t want_rejects = kActorFlood + kEnvFlood + 2;

  const auto& scored = rig.scored;
  const auto& last = rig.last;
  rig.Collect([&] {
    return !scored.empty() && last && last->rejects.total() == want_rejects && last->episodes == 1;
  }, deadline);
  if (HasFatalFailure()) return;
  using idl::RejectCause;
  EXPECT_EQ(last->rejects.by_cause[static_cast<int>(RejectCause::kOther)], want_rejects)
      << "logs in " << logs;
  EXPECT_EQ(last->rejects.total(), want_rejects);
  // Refused before the assembler: not a single episode opened (nor dropped) by the flood.
  EXPECT_EQ(last->dropped_episodes, 0u);
  EXPECT_EQ(last->episodes, 1u);
  EXPECT_EQ(last->steps, 3u);
  ASSERT_EQ(scored.size(), 1u);
  EXPECT_EQ(scored[0].episode_id, 9u);
  rig.Stop();
  // One warning line for the cause, naming the first refused id and the config field; the
  // progress line counts every refusal.
  const std::string log = ReadLog(logs / "learner.log");
  EXPECT_NE(log.find("actor_id 1 out of range 0..0 (distributed.num_actors"), std::string::npos)
      << log;
  EXPECT_NE(log.find(std::to_string(want_rejects) + " rejected"), std::string::npos) << log;
}

}  // namespace
}  // namespace cemrrl::testing
