// Multi-host over real (virtual) links: the learner runs in one network namespace, the
// launcher with two actors (--learners none) in another; they talk only over a veth pair
// with addresses 10.231.<n>.1/30 and .2/30 that exist nowhere but inside the namespaces,
// with deploy/cyclonedds/multihost-template.xml as the Cyclone XML (unicast peer,
// multicast off). Training must proceed: policy versions rise in the actor namespace.
// Needs root (CI runs as root). Namespaces are removed on exit and before starting.
#include <gtest/gtest.h>

#include "netns_harness.h"

namespace cemrrl::testing {
namespace {

using std::chrono::seconds;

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
    const std::vector<std::string> dds_env_a = {
        "CEMRRL_DDS_IFACE_ADDR=" + ns.addr_a(), "CEMRRL_DDS_PEER_1=" + ns.addr_b(),
        "CYCLONEDDS_URI=file://" + xml.string(), "CEMRRL_DDS_CONFIG=" + xml.string(),
        "CEMRRL_SECURITY_DIR=" + sec.string()};
    const std::vector<std::string> dds_env_b = {
        "CEMRRL_DDS_IFACE_ADDR=" + ns.addr_b(), "CEMRRL_DDS_PEER_1=" + ns.addr_a(),
        "CYCLONEDDS_URI=file://" + xml.string(), "CEMRRL_DDS_CONFIG=" + xml.string(),
        "CEMRRL_SECURITY_DIR=" + sec.string()};
    const std::string config = SourcePath("deploy/configs/smoke.pbtxt");
    TestProcess learner({"/usr/sbin/ip", "netns", "exec", ns.a(), CEMRRL_BIN, "learner",
                         "--config", config, "--role", "both", "--episodes", "0", "--run-id", run,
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

}  // namespace
}  // namespace cemrrl::testing
