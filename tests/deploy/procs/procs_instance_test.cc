// A real `cemrrl actor` between two learner instances of one run: while the instance it
// follows is alive (its Status keeps coming) the other's weights are ignored even though
// their version is lower (the hijack of the security issue); once the followed one falls
// silent the actor takes the other's weights (a learner restarted from scratch).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>
#include <tuple>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/validate.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "child_process.h"
#include "procs_test_util.h"

namespace cemrrl::testing {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

idl::PolicyWeightsMsg Weights(const learner::TrainOptions& train, const std::string& run,
                              uint64_t version, uint64_t instance) {
  idl::PolicyWeightsMsg w;
  w.run_id = run;
  w.version = version;
  w.instance = instance;
  for (int r = 0; r < nn::kRobots; ++r) {
    const nn::Policy p(train.actor, 100 + r + static_cast<int>(version));
    w.architecture = p.fingerprint();
    w.robot_params.emplace_back(p.values().begin(), p.values().end());
  }
  w.checksum = idl::WeightsChecksum(w);
  return w;
}

TEST(ProcsInstance, ActorIgnoresASecondLiveLearnerAndFollowsItOnceTheFirstIsGone) {
  const std::string run = UniqueRunId("instance");
  const int domain = UniqueDomain(9);
  const std::vector<std::string> sets = {
      "distributed.domain_id=" + std::to_string(domain),
      "distributed.cyclone_config=" + LoopbackXml(), "distributed.mode=THROUGHPUT",
      "distributed.weight_swap=STEP", "distributed.max_policy_lag=1000000"};
  Result<proto::RunConfig> config = idl::LoadConfig(SmokeConfig(), sets);
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  Result<learner::TrainOptions> train = learner::MakeTrainOptions(*config);
  ASSERT_TRUE(train.ok());
  Result<idl::Participant> p = idl::Participant::Create({static_cast<uint32_t>(domain), LoopbackXml()});
  ASSERT_TRUE(p.ok());
  auto wt = idl::Topic<idl::PolicyWeightsMsg>::Create(*p);
  auto st = idl::Topic<idl::StatusMsg>::Create(*p);
  auto tt = idl::Topic<idl::TransitionMsg>::Create(*p);
  ASSERT_TRUE(wt.ok() && st.ok() && tt.ok());
  auto weights_a = idl::Writer<idl::PolicyWeightsMsg>::Create(*p, *wt, run);
  auto weights_b = idl::Writer<idl::PolicyWeightsMsg>::Create(*p, *wt, run);
  auto status = idl::Writer<idl::StatusMsg>::Create(*p, *st, run);
  auto transitions = idl::Reader<idl::TransitionMsg>::Create(*p, *tt, run);
  ASSERT_TRUE(weights_a.ok() && weights_b.ok() && status.ok() && transitions.ok());

  constexpr uint64_t kA = 0xAAAA, kB = 0xBBBB;
  std::atomic<bool> a_alive{true}, b_alive{false}, stop{false};
  // The learners' 10 Hz heartbeats (as RoleReporter at start-up).
  std::thread heartbeats([&] {
    while (!stop.load()) {
      for (auto [alive, instance, pid] : {std::tuple{&a_alive, kA, 1111u}, std::tuple{&b_alive, kB, 2222u}}) {
        if (!alive->load()) continue;
        idl::StatusMsg s;
        s.run_id = run;
        s.process_id = "learner-ac";
        s.role = "learner-ac";
        s.pid = pid;
        s.instance = instance;
        s.policy_version = instance == kA ? 10 : 3;
        (void)status->Write(s);
      }
      std::this_thread::sleep_for(milliseconds(100));
    }
  });
  ASSERT_TRUE(weights_a->Write(Weights(*train, run, 10, kA)).ok());
  const std::filesystem::path logs = LogDir("instance");
  ChildProcess actor(CemrrlArgs("actor", sets, {"--actor-id", "0", "--run-id", run, "--until-stopped"}),
                     (logs / "actor.log").string());
  // Highest version the actor acted with among the transitions of one period.
  std::vector<idl::TransitionMsg> batch;
  auto versions_for = [&](milliseconds period) {
    std::set<uint64_t> seen;
    const auto deadline = Clock::now() + period;
    while (Clock::now() < deadline) {
      if (!transitions->Take(&batch, 512, milliseconds(20)).ok()) break;
      for (const auto& t : batch) seen.insert(t.step.policy_version);
    }
    return seen;
  };
  auto acting_with = [&](uint64_t v, milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      if (versions_for(milliseconds(100)).count(v)) return true;
    }
    return false;
  };
  ASSERT_TRUE(acting_with(10, milliseconds(20000))) << "logs in " << logs;
  // A second learner instance, lower version, while the first is alive: ignored.
  b_alive = true;
  ASSERT_TRUE(weights_b->Write(Weights(*train, run, 3, kB)).ok());
  const std::set<uint64_t> during = versions_for(milliseconds(2500));
  EXPECT_FALSE(during.empty());
  EXPECT_EQ(during.count(3), 0u) << "took the second live learner's weights; logs in " << logs;
  // The first falls silent (died): within its 3 s grace the actor follows the second.
  a_alive = false;
  EXPECT_TRUE(acting_with(3, milliseconds(10000))) << "logs in " << logs;
  stop = true;
  heartbeats.join();
  actor.Signal(SIGTERM);
  // Keep reading while it stops: in faithful mode a transition write blocked by our full
  // queue finishes before the actor exits, and nothing else drains the queue here.
  std::optional<int> exit_code;
  const auto deadline = Clock::now() + milliseconds(8000);
  while (!(exit_code = actor.Wait(milliseconds(0))) && Clock::now() < deadline) {
    (void)transitions->Take(&batch, 512, milliseconds(20));
  }
  EXPECT_EQ(exit_code, std::optional<int>(0)) << "logs in " << logs;
  std::ifstream in(logs / "actor.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("is alive (a second learner"), std::string::npos) << log;
  EXPECT_NE(log.find("a new learner instance"), std::string::npos) << log;
}

}  // namespace
}  // namespace cemrrl::testing
