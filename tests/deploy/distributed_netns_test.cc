// Multi-host over real (virtual) links, with deploy/cyclonedds/multihost-template.xml as
// the Cyclone XML (unicast peers, multicast off, DDS Security on). First test: the learner
// runs in one network namespace, the launcher with two actors (--learners none) in another,
// over a veth pair with addresses 10.231.<n>.1/30 and .2/30 that exist nowhere but inside
// the namespaces; policy versions must rise in the actor namespace. Second test: three hosts
// on a bridge, a late actor host (below). Needs root (CI runs as root). Namespaces are
// removed on exit and before starting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <map>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

// The Cyclone and security environment of one "host": its own address and its peers',
// with the shipped multi-host template (Cyclone expands the variables per process).
std::vector<std::string> HostEnv(const std::string& iface, const std::vector<std::string>& peers,
                                 const fs::path& xml, const fs::path& sec) {
  std::vector<std::string> env = {"CEMRRL_DDS_IFACE_ADDR=" + iface,
                                  "CYCLONEDDS_URI=file://" + xml.string(),
                                  "CEMRRL_DDS_CONFIG=" + xml.string(),
                                  "CEMRRL_SECURITY_DIR=" + sec.string()};
  for (size_t k = 0; k < peers.size(); ++k) {
    env.push_back("CEMRRL_DDS_PEER_" + std::to_string(k + 1) + "=" + peers[k]);
  }
  return env;
}

TEST(DistributedNetns, LearnerAndActorsInDifferentNamespacesTrain) {
  ASSERT_EQ(::geteuid(), 0u) << "needs root for ip netns (CI runs as root)";
  const std::string tmpl = ReadText(SourcePath("deploy/cyclonedds/multihost-template.xml"));
  // The template must be unicast-only: named peers, multicast off everywhere.
  ASSERT_NE(tmpl.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  ASSERT_NE(tmpl.find("multicast=\"false\""), std::string::npos);
  ASSERT_NE(tmpl.find("<Peer Address=\"${CEMRRL_DDS_PEER_1"), std::string::npos);
  // And secured: across hosts every participant must hold this run's certificate.
  ASSERT_NE(tmpl.find("<Security>"), std::string::npos);

  const fs::path dir = FreshDir("netns");
  const std::string run = UniqueRunId("netns");
  const std::string domain = std::to_string(TestDomain(4));
  // The shipped template itself: Cyclone expands ${CEMRRL_DDS_IFACE_ADDR} and
  // ${CEMRRL_DDS_PEER_1} from each process's environment (unset peers default to this host).
  const fs::path xml = SourcePath("deploy/cyclonedds/multihost-template.xml");
  // One run folder for both "hosts", as copied to each of them.
  const fs::path sec = dir / "security";
  ASSERT_EQ(Shell(std::string(CEMRRL_BIN) + " security init --dir " + sec.string()), 0);
  {
    const NetnsPair ns("cemrrl-test-lrn", "cemrrl-test-act", 77);
    ASSERT_TRUE(ns.ok()) << "could not set up the namespaces";
    // The addresses exist only inside the namespaces, not on the host.
    ASSERT_EQ(NetnsPair::In(ns.a(), "sh -c 'ip -o addr show | grep -q \" " + ns.addr_a() + "/30\"'"), 0);
    ASSERT_EQ(NetnsPair::In(ns.b(), "sh -c 'ip -o addr show | grep -q \" " + ns.addr_b() + "/30\"'"), 0);
    ASSERT_NE(Shell("sh -c 'ip -o addr show | grep -q \" 10.231.77.\"'"), 0);
    const std::vector<std::string> dds_env_a = HostEnv(ns.addr_a(), {ns.addr_b()}, xml, sec);
    const std::vector<std::string> dds_env_b = HostEnv(ns.addr_b(), {ns.addr_a()}, xml, sec);
    const std::string config = SourcePath("deploy/configs/smoke.pbtxt");
    TestProcess learner({"/usr/sbin/ip", "netns", "exec", ns.a(), CEMRRL_BIN, "learner",
                         "--config", config, "--role", "both", "--until-stopped", "--run-id", run,
                         "--set", "distributed.domain_id=" + domain, "--set",
                         "distributed.cyclone_config=" + xml.string(), "--set",
                         "distributed.num_actors=2", "--set",
                         "train.checkpoint_dir=" + (dir / "ckpt").string(), "--security",
                         sec.string()},
                        dir / "learner.log", dds_env_a);
    TestProcess launcher({"/usr/sbin/ip", "netns", "exec", ns.b(), CEMRRL_BIN, "launch",
                          "--config", config, "--learners", "none", "--actors", "2",
                          "--episodes", "30", "--run-id", run, "--runs-dir",
                          (dir / "runs").string(), "--domain", domain, "--dds-config",
                          xml.string(), "--eval-episodes", "2", "--max-seconds", "60",
                          "--security", sec.string()},
                         dir / "launcher.log", dds_env_b);
    ASSERT_EQ(launcher.Wait(seconds(75)), 0)
        << ReadText(dir / "launcher.log") << "\n--- learner:\n" << ReadText(dir / "learner.log");
    const auto summary = ReadKeyValues(dir / "runs" / run / "summary.txt");
    EXPECT_EQ(Int(summary, "episodes"), 30);
    // Versions rose in the actor namespace: both actors acted with new weights, and the
    // weights crossed the link (the launcher's own reader saw several versions).
    EXPECT_GT(Int(summary, "max_version.actor0"), 0);
    EXPECT_GT(Int(summary, "max_version.actor1"), 0);
    EXPECT_GE(Int(summary, "weights_received"), 2);
    EXPECT_GT(Int(summary, "newest_policy_version"), 0);
    // The learner across the link ingested what the actors produced.
    EXPECT_EQ(SumStatus(summary, "learner-intrinsic", "episodes") +
                  SumStatus(summary, "learner-intrinsic", "dropped_episodes"), 30);
    learner.Signal(SIGTERM);
    EXPECT_EQ(learner.Wait(seconds(20)), 0) << ReadText(dir / "learner.log");
    EXPECT_TRUE(fs::exists(dir / "ckpt" / "learner-latest.ckpt"));
  }
  // Cleaned up: neither namespace is left behind.
  EXPECT_NE(Shell("ip netns pids cemrrl-test-lrn"), 0);
  EXPECT_NE(Shell("ip netns pids cemrrl-test-act"), 0);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

// One learner host and two actor hosts on one switch, 2 actors each; the second actor host
// joins once the learner has published several versions. Every episode the four actors
// played is ingested, every actor leaves with all its episodes acknowledged, and the late
// actors play their first episode with weights at least as new as the newest published
// before they started (transient-local weights reach a late reader at once).
// Counted from the actors' and the learner's own logs and rows: a launcher's monitor sees
// another host's EpisodeStats only once discovery across the link is complete.
TEST(DistributedNetns, TwoActorHostsAndALateJoinerLoseNothing) {
  ASSERT_EQ(::geteuid(), 0u) << "needs root for ip netns (CI runs as root)";
  const fs::path dir = FreshDir("netns-lan");
  const std::string run = UniqueRunId("netns-lan");
  const std::string domain = std::to_string(TestDomain(5));
  const fs::path xml = SourcePath("deploy/cyclonedds/multihost-template.xml");
  const fs::path sec = dir / "security";
  ASSERT_EQ(Shell(std::string(CEMRRL_BIN) + " security init --dir " + sec.string()), 0);
  const std::string config = SourcePath("deploy/configs/smoke.pbtxt");
  const fs::path learner_rows = dir / "learner_metrics.csv";
  long long joined_at = 0;  // the newest version published before the second host started
  {
    const NetnsLan lan("cemrrl-test-sw", {"cemrrl-test-l", "cemrrl-test-a1", "cemrrl-test-a2"}, 78);
    ASSERT_TRUE(lan.ok()) << "could not set up the namespaces";
    const auto env = [&](size_t k) {
      std::vector<std::string> peers;
      for (size_t j = 0; j < 3; ++j) {
        if (j != k) peers.push_back(lan.addr(j));
      }
      return HostEnv(lan.addr(k), peers, xml, sec);
    };
    // The whole cluster's actor ids, 0-3, for every process.
    const std::vector<std::string> common = {"--config", config, "--run-id", run, "--set",
                                             "distributed.num_actors=4", "--security", sec.string()};
    auto argv = [&](size_t host, std::vector<std::string> args) {
      std::vector<std::string> a = {"/usr/sbin/ip", "netns", "exec", lan.host(host), CEMRRL_BIN};
      a.insert(a.end(), args.begin(), args.end());
      a.insert(a.end(), common.begin(), common.end());
      return a;
    };
    TestProcess learner(argv(0, {"learner", "--role", "both", "--until-stopped", "--metrics",
                                 learner_rows.string(), "--set", "distributed.domain_id=" + domain,
                                 "--set", "distributed.cyclone_config=" + xml.string(), "--set",
                                 "train.checkpoint_dir=" + (dir / "ckpt").string()}),
                        dir / "learner.log", env(0));
    auto launch = [&](size_t host, const std::string& first_id) {
      return argv(host, {"launch", "--learners", "none", "--actors", "2", "--first-actor-id",
                         first_id, "--episodes", "100000", "--runs-dir",
                         (dir / ("host" + std::to_string(host))).string(), "--domain", domain,
                         "--dds-config", xml.string(), "--eval-episodes", "0", "--max-seconds",
                         "100"});
    };
    TestProcess first(launch(1, "0"), dir / "launcher1.log", env(1));
    // The newest version a host's monitor has seen the learner publish, and a process's
    // newest episode count there.
    const auto newest = [&](size_t host, const std::string& process, const std::string& field) {
      long long v = -1;
      for (const auto& row : ReadCsv(dir / ("host" + std::to_string(host)) / run / "status.csv")) {
        if (row.count("process_id") && row.at("process_id") == process) {
          v = std::max(v, std::atoll(row.at(field).c_str()));
        }
      }
      return v;
    };
    ASSERT_TRUE(WaitUntil([&] {
      joined_at = newest(1, "learner-ac", "policy_version");
      return joined_at >= 3;
    }, seconds(60))) << ReadText(dir / "launcher1.log") << "\n--- learner:\n" << ReadText(dir / "learner.log");
    TestProcess second(launch(2, "2"), dir / "launcher2.log", env(2));
    EXPECT_TRUE(WaitUntil([&] {
      return newest(2, "actor-2", "episodes") >= 10 && newest(2, "actor-3", "episodes") >= 10;
    }, seconds(60))) << ReadText(dir / "launcher2.log");
    second.Signal(SIGTERM);
    ASSERT_EQ(second.Wait(seconds(40)), 0) << ReadText(dir / "launcher2.log");
    first.Signal(SIGTERM);
    ASSERT_EQ(first.Wait(seconds(40)), 0) << ReadText(dir / "launcher1.log");
    learner.Signal(SIGTERM);
    ASSERT_EQ(learner.Wait(seconds(20)), 0) << ReadText(dir / "learner.log");
  }
  // What each actor played, from its own last line, and that it left nothing unacknowledged;
  // its own host's metrics.csv has a row for every one of those episodes (the actors waited
  // for their launcher's monitor, not just for the first monitor to match).
  long long played = 0;
  for (int a = 0; a < 4; ++a) {
    const fs::path host = dir / ("host" + std::to_string(a < 2 ? 1 : 2)) / run;
    const fs::path log = host / "logs" / ("actor-" + std::to_string(a) + ".log");
    const std::string text = ReadText(log);
    const std::string tag = "actor " + std::to_string(a) + ": stopped after ";
    const size_t at = text.rfind(tag);
    ASSERT_NE(at, std::string::npos) << log << "\n" << text;
    const long long episodes = std::atoll(text.c_str() + at + tag.size());
    EXPECT_GT(episodes, 0) << log;
    EXPECT_EQ(text.find("leaving with"), std::string::npos) << log << "\n" << text;
    long long rows_here = 0;
    for (const auto& row : ReadCsv(host / "metrics.csv")) {
      rows_here += row.count("actor") && row.at("actor") == std::to_string(a);
    }
    EXPECT_EQ(rows_here, episodes) << "actor " << a << " in " << host / "metrics.csv";
    played += episodes;
  }
  // The learner, across the switch, ingested exactly those: one row per episode, no stream
  // twice, none missing.
  const auto rows = ReadCsv(learner_rows);
  EXPECT_EQ(static_cast<long long>(rows.size()), played);
  std::map<std::string, long long> per_actor;
  long long first_version = -1;
  for (const auto& row : rows) {
    ++per_actor[row.at("actor")];
    if (row.at("actor") == "2" && row.at("actor_episode") == "0") {
      first_version = std::atoll(row.at("policy_version").c_str());
    }
  }
  EXPECT_EQ(per_actor.size(), 4u);
  // The late actors started from the newest weights, not from their own initial ones.
  EXPECT_GE(first_version, joined_at);
  for (const char* ns : {"cemrrl-test-sw", "cemrrl-test-l", "cemrrl-test-a1", "cemrrl-test-a2"}) {
    EXPECT_NE(Shell("ip netns pids " + UniqueNetns(ns)), 0) << ns;
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);  // kept for post-mortems
}

}  // namespace
}  // namespace cemrrl::testing
