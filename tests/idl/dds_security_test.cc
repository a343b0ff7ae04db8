// DDS Security replays of the attacks of the security issue: a foreign participant (no
// certificate, or one from another run's CA) forging PolicyWeights, EpisodeStats or
// Transitions, flooding, and an actor identity publishing PolicyWeights. Each attacker
// runs in its own process (this binary re-executed with --attacker), as a real one would;
// the victims are secured participants in this process. A control case without security
// shows the same attacker does get through, so "nothing arrived" is not the harness failing.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cemrrl/idl/security.h"
#include "dds_test_util.h"

namespace cemrrl::idl::testing {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Domains 100..229 apart from the other DDS tests' pid-derived ones: salt per test.
uint32_t Domain(int salt) { return 100 + static_cast<uint32_t>(getpid() * 7 + salt * 13) % 130; }

fs::path TempRoot() {
  static const fs::path root = [] {
    const fs::path p = fs::temp_directory_path() / ("cemrrl_sec_" + std::to_string(getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return root;
}

// The run's folder and a foreign run's (another CA), made once per test process.
const std::string& RunDir() {
  static const std::string dir = [] {
    const std::string d = (TempRoot() / "run").string();
    const Status st = CreateSecurityDir({d});
    if (!st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
      std::abort();
    }
    return d;
  }();
  return dir;
}
const std::string& ForeignDir() {
  static const std::string dir = [] {
    const std::string d = (TempRoot() / "foreign").string();
    if (!CreateSecurityDir({d}).ok()) std::abort();
    return d;
  }();
  return dir;
}

Participant Secured(uint32_t domain, const std::string& identity, bool encrypt = false) {
  Result<Participant> p = Participant::Create({domain, "", {RunDir(), identity, encrypt}});
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  if (!p.ok()) std::abort();
  return std::move(p).value();
}

// ---- the attacker process ---------------------------------------------------------------

struct AttackSpec {
  std::string kind;      // weights | stats | transition
  uint32_t domain = 0;
  std::string run_id;
  std::string dir;       // "-" = no security
  std::string identity;  // with dir
  int count = 50;        // samples at most
  int millis = 1200;     // and for at most this long
  int period_ms = 20;    // between samples (0 = flood)
};

std::vector<std::string> AttackArgs(const AttackSpec& a) {
  return {"--attacker",          a.kind,     std::to_string(a.domain), a.run_id, a.dir,
          a.identity.empty() ? "-" : a.identity, std::to_string(a.count), std::to_string(a.millis),
          std::to_string(a.period_ms)};
}

template <typename T>
int Publish(const Participant& p, const AttackSpec& a, const T& sample) {
  Result<Topic<T>> topic = Topic<T>::Create(p);
  if (!topic.ok()) {
    std::printf("topic refused: %s\n", topic.status().ToString().c_str());
    return 11;
  }
  Result<Writer<T>> w = Writer<T>::Create(p, *topic, a.run_id);
  if (!w.ok()) {
    std::printf("writer refused: %s\n", w.status().ToString().c_str());
    return 12;
  }
  const auto deadline = Clock::now() + milliseconds(a.millis);
  int written = 0, max_matched = 0;
  while (written < a.count && Clock::now() < deadline) {
    Result<int> m = w->MatchedReaders();
    if (m.ok()) max_matched = std::max(max_matched, *m);
    if (w->Write(sample).ok()) ++written;
    if (a.period_ms > 0) std::this_thread::sleep_for(milliseconds(a.period_ms));
  }
  std::printf("written=%d max_matched=%d\n", written, max_matched);
  return 0;
}

constexpr uint64_t kGoodVersion = 5;

// A legitimate actor: waits for the learner's weights, then sends 5 transitions; exit 0
// only if the weights arrived intact.
int PlayActor(const Participant& p, const AttackSpec& a) {
  auto wt = Topic<PolicyWeightsMsg>::Create(p);
  auto tt = Topic<TransitionMsg>::Create(p);
  if (!wt.ok() || !tt.ok()) return 11;
  auto reader = Reader<PolicyWeightsMsg>::Create(p, *wt, a.run_id);
  auto writer = Writer<TransitionMsg>::Create(p, *tt, a.run_id);
  if (!reader.ok() || !writer.ok()) return 12;
  const ExpectedLayout l = MakeLayout(a.run_id);
  const std::vector<PolicyWeightsMsg> got = TakeAtLeast(*reader, 1, milliseconds(a.millis));
  std::printf("weights=%zu\n", got.size());
  if (got.size() != 1 || !(got[0] == MakeWeights(l, kGoodVersion))) return 13;
  if (!writer->WaitForReaders(1, milliseconds(a.millis)).ok()) return 14;
  for (uint32_t t = 0; t < 5; ++t) {
    if (!writer->Write(MakeTransition(l, t)).ok()) return 15;
  }
  return writer->WaitForAcks(milliseconds(a.millis)).ok() ? 0 : 16;
}

int AttackerMain(int argc, char** argv) {
  if (argc < 10) return 2;
  AttackSpec a{argv[2], static_cast<uint32_t>(std::atoi(argv[3])), argv[4], argv[5], argv[6],
               std::atoi(argv[7]), std::atoi(argv[8]), std::atoi(argv[9])};
  SecurityOptions sec;
  if (a.dir != "-") sec = {a.dir, a.identity, argc > 10 && std::string(argv[10]) == "encrypt"};
  Result<Participant> p = Participant::Create({a.domain, "", sec});
  if (!p.ok()) {
    std::printf("participant refused: %s\n", p.status().ToString().c_str());
    return 10;
  }
  const ExpectedLayout l = MakeLayout(a.run_id);
  if (a.kind == "weights") {
    PolicyWeightsMsg w = MakeWeights(l, 1u << 30);  // far ahead: actors would jump to it
    for (auto& r : w.robot_params) std::fill(r.begin(), r.end(), 0.0f);
    w.checksum = WeightsChecksum(w);
    return Publish(*p, a, w);
  }
  if (a.kind == "good-weights") return Publish(*p, a, MakeWeights(l, kGoodVersion));
  if (a.kind == "actor") return PlayActor(*p, a);
  if (a.kind == "stats") {
    EpisodeStatsMsg s;
    s.run_id = a.run_id;
    s.actor_id = 0;
    s.episode_id = 999;
    s.outcome = Outcome::kSuccess;
    s.return_ext = 1e6f;
    return Publish(*p, a, s);
  }
  if (a.kind == "transition") return Publish(*p, a, MakeTransition(l, 0));
  return 2;
}

// Runs the attacker to its end; its output goes to *log.
int RunAttacker(const AttackSpec& a, std::string* log, bool encrypt = false) {
  const fs::path out = TempRoot() / ("attacker-" + std::to_string(a.domain) + "-" + a.kind + ".log");
  std::vector<std::string> args = {"/proc/self/exe"};
  for (const std::string& s : AttackArgs(a)) args.push_back(s);
  args.push_back(encrypt ? "encrypt" : "sign");
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* f = std::freopen(out.c_str(), "w", stdout);
    (void)f;
    std::vector<char*> cargs;
    for (std::string& s : args) cargs.push_back(s.data());
    cargs.push_back(nullptr);
    execv("/proc/self/exe", cargs.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream in(out);
  log->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Starts the attacker, reads on `reader` while it runs and a moment after.
template <typename T>
size_t ReceivedDuringAttack(Reader<T>& reader, const AttackSpec& a, std::string* log, int* rc) {
  size_t got = 0;
  std::atomic<bool> done{false};
  std::thread attacker([&] {
    *rc = RunAttacker(a, log);
    done = true;
  });
  std::vector<T> batch;
  while (!done.load()) {
    Result<size_t> n = reader.Take(&batch, 256, milliseconds(50));
    if (n.ok()) got += *n;
  }
  attacker.join();
  // What the attacker wrote last has had time to arrive.
  const auto deadline = Clock::now() + milliseconds(300);
  while (Clock::now() < deadline) {
    Result<size_t> n = reader.Take(&batch, 256, milliseconds(50));
    if (n.ok()) got += *n;
  }
  return got;
}

// ---- tests --------------------------------------------------------------------------------

TEST(DdsSecurity, InitWritesEveryFileAndKeysArePrivate) {
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "learner.pem", "actor.pem",
                        "monitor.pem", "governance_sign.p7s", "governance_encrypt.p7s",
                        "permissions_learner.p7s", "permissions_actor.p7s", "permissions_monitor.p7s",
                        "permissions.xml"}) {
    EXPECT_TRUE(fs::exists(fs::path(RunDir()) / f)) << f;
  }
  for (const char* k : {"identity_ca.key", "permissions_ca.key", "learner.key", "actor.key",
                        "monitor.key"}) {
    struct stat st {};
    ASSERT_EQ(::stat((fs::path(RunDir()) / k).c_str(), &st), 0) << k;
    EXPECT_EQ(st.st_mode & 0777, 0600u) << k;
  }
  // A second init on the same folder would replace the CA under live processes.
  EXPECT_EQ(CreateSecurityDir({RunDir()}).code(), ErrorCode::kFailedPrecondition);
  for (const char* id : kSecurityIdentities) {
    EXPECT_TRUE(CheckSecurity({RunDir(), id, false}).ok()) << id;
    EXPECT_TRUE(CheckSecurity({RunDir(), id, true}).ok()) << id;
  }
}

// The grants name the topics by their DDS names: a renamed topic must not silently lose
// (or escape) its rule.
TEST(DdsSecurity, PermissionsNameEveryTopic) {
  std::ifstream in(fs::path(RunDir()) / "permissions.xml");
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* t : {TopicTraits<TransitionMsg>::kName, TopicTraits<TrajectoryMsg>::kName,
                        TopicTraits<PolicyWeightsMsg>::kName, TopicTraits<EpisodeStatsMsg>::kName,
                        TopicTraits<StatusMsg>::kName}) {
    EXPECT_NE(xml.find(std::string("<topic>") + t + "</topic>"), std::string::npos) << t;
  }
}

TEST(DdsSecurity, BadFoldersAreOneLineNamingTheFile) {
  const fs::path bad = TempRoot() / "bad";
  fs::remove_all(bad);
  fs::copy(RunDir(), bad);
  fs::remove(bad / "actor.pem");
  Status st = CheckSecurity({bad.string(), "actor", false});
  EXPECT_EQ(st.code(), ErrorCode::kNotFound);
  EXPECT_NE(st.message().find((bad / "actor.pem").string()), std::string::npos) << st.message();
  EXPECT_EQ(st.message().find('\n'), std::string::npos);
  // A certificate of another CA.
  fs::copy_file(fs::path(ForeignDir()) / "actor.pem", bad / "actor.pem");
  st = CheckSecurity({bad.string(), "actor", false});
  EXPECT_EQ(st.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("not issued by the identity CA"), std::string::npos) << st.message();
  // A key that is not the certificate's.
  fs::remove(bad / "actor.pem");
  fs::copy_file(fs::path(RunDir()) / "actor.pem", bad / "actor.pem");
  fs::remove(bad / "actor.key");
  fs::copy_file(fs::path(RunDir()) / "learner.key", bad / "actor.key");
  st = CheckSecurity({bad.string(), "actor", false});
  EXPECT_NE(st.message().find("does not belong"), std::string::npos) << st.message();
  // An unreadable key (root reads anything: then only check the garbage case).
  {
    std::ofstream(bad / "actor.key") << "garbage";
  }
  st = CheckSecurity({bad.string(), "actor", false});
  EXPECT_NE(st.message().find((bad / "actor.key").string()), std::string::npos) << st.message();
  // Governance signed by another permissions CA.
  fs::copy_file(fs::path(ForeignDir()) / "governance_sign.p7s", bad / "governance_sign.p7s",
                fs::copy_options::overwrite_existing);
  st = CheckSecurity({bad.string(), "learner", false});
  EXPECT_NE(st.message().find("governance_sign.p7s"), std::string::npos) << st.message();
  // Participant creation reports the same, and never crashes.
  Result<Participant> p = Participant::Create({Domain(1), "", {bad.string(), "learner", false}});
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("governance_sign.p7s"), std::string::npos);
  EXPECT_FALSE(Participant::Create({Domain(1), "", {bad.string(), "nobody", false}}).ok());
  EXPECT_FALSE(Participant::Create({Domain(1), "", {(TempRoot() / "none").string(), "actor", false}}).ok());
}

// Positive: learner (here) -> actor (another process) weights, actor -> learner transitions.
void ExpectSecuredTrafficFlows(uint32_t domain, bool encrypt) {
  const std::string run = UniqueRunId("sec-ok");
  const ExpectedLayout l = MakeLayout(run);
  Participant learner = Secured(domain, "learner", encrypt);
  auto wt = Topic<PolicyWeightsMsg>::Create(learner);
  auto tt = Topic<TransitionMsg>::Create(learner);
  ASSERT_TRUE(wt.ok() && tt.ok());
  auto ww = Writer<PolicyWeightsMsg>::Create(learner, *wt, run);
  auto tr = Reader<TransitionMsg>::Create(learner, *tt, run);
  ASSERT_TRUE(ww.ok()) << ww.status().ToString();
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  // Transient-local keep-last 1: the actor gets it whenever it joins.
  ASSERT_TRUE(ww->Write(MakeWeights(l, kGoodVersion)).ok());
  AttackSpec actor{"actor", domain, run, RunDir(), "actor", 0, 8000};
  std::string log;
  int rc = -1;
  std::vector<TransitionMsg> got;
  std::thread child([&] { rc = RunAttacker(actor, &log, encrypt); });
  got = TakeAtLeast(*tr, 5, milliseconds(10000));
  child.join();
  EXPECT_EQ(rc, 0) << log;
  ASSERT_EQ(got.size(), 5u) << log;
  EXPECT_EQ(got[4], MakeTransition(l, 4));
}

TEST(DdsSecurity, SignedTrafficBetweenLearnerAndActorFlows) { ExpectSecuredTrafficFlows(Domain(2), false); }
TEST(DdsSecurity, EncryptedTrafficBetweenLearnerAndActorFlows) { ExpectSecuredTrafficFlows(Domain(3), true); }

// (b) An actor's certificate does not let it write weights (nor trajectories).
TEST(DdsSecurity, ActorIdentityCannotPublishWeights) {
  const uint32_t domain = Domain(4);
  const std::string run = UniqueRunId("sec-b");
  Participant victim = Secured(domain, "actor");
  auto topic = Topic<PolicyWeightsMsg>::Create(victim);
  ASSERT_TRUE(topic.ok());
  auto reader = Reader<PolicyWeightsMsg>::Create(victim, *topic, run);
  ASSERT_TRUE(reader.ok());
  // In this process: the local permission check refuses the writer.
  {
    Participant actor = Secured(domain, "actor");
    auto t = Topic<PolicyWeightsMsg>::Create(actor);
    ASSERT_TRUE(t.ok());
    EXPECT_FALSE(Writer<PolicyWeightsMsg>::Create(actor, *t, run).ok());
    auto tj = Topic<TrajectoryMsg>::Create(actor);
    EXPECT_FALSE(tj.ok() && Writer<TrajectoryMsg>::Create(actor, *tj, run).ok());
  }
  // And from another process with the actor identity.
  std::string log;
  int rc = -1;
  const size_t got = ReceivedDuringAttack(*reader, {"weights", domain, run, RunDir(), "actor"}, &log, &rc);
  EXPECT_EQ(got, 0u) << log;
  EXPECT_TRUE(rc == 11 || rc == 12) << "the writer must be refused: rc " << rc << "\n" << log;
}

// (a) Forged weights from a participant without a certificate / with another run's.
TEST(DdsSecurity, ForgedWeightsFromForeignParticipantsNeverArrive) {
  const uint32_t domain = Domain(5);
  const std::string run = UniqueRunId("sec-a");
  Participant actor = Secured(domain, "actor");
  auto ta = Topic<PolicyWeightsMsg>::Create(actor);
  ASSERT_TRUE(ta.ok());
  auto reader = Reader<PolicyWeightsMsg>::Create(actor, *ta, run);
  ASSERT_TRUE(reader.ok());
  for (const AttackSpec& a : {AttackSpec{"weights", domain, run, "-", ""},
                              AttackSpec{"weights", domain, run, ForeignDir(), "learner"}}) {
    std::string log;
    int rc = -1;
    EXPECT_EQ(ReceivedDuringAttack(*reader, a, &log, &rc), 0u) << a.dir << "\n" << log;
    EXPECT_EQ(rc, 0) << log;  // it could write: only nobody listened
    EXPECT_NE(log.find("max_matched=0"), std::string::npos) << log;
  }
  // The run's learner (another process) does get through to the same reader.
  std::string log;
  int rc = -1;
  EXPECT_GT(ReceivedDuringAttack(*reader, {"good-weights", domain, run, RunDir(), "learner"}, &log, &rc), 0u)
      << log;
  EXPECT_EQ(rc, 0) << log;
}

// (c) Forged EpisodeStats (read by the launcher's monitor) and Transitions (the learner);
// the run's actor identity is the control that the reader listens.
void ExpectForgeryRefused(const std::string& kind, const std::string& victim_identity, int salt) {
  const uint32_t domain = Domain(salt);
  const std::string run = UniqueRunId("sec-c");
  Participant victim = Secured(domain, victim_identity);
  size_t forged = 0, legit = 0;
  std::string log;
  int rc = -1;
  auto run_all = [&](auto& reader) {
    for (const std::string& dir : {std::string("-"), ForeignDir()}) {
      forged = ReceivedDuringAttack(reader, {kind, domain, run, dir, "actor"}, &log, &rc);
      EXPECT_EQ(forged, 0u) << dir << "\n" << log;
      EXPECT_NE(log.find("max_matched=0"), std::string::npos) << log;
    }
    legit = ReceivedDuringAttack(reader, {kind, domain, run, RunDir(), "actor"}, &log, &rc);
    EXPECT_GT(legit, 0u) << log;
  };
  if (kind == "stats") {
    auto t = Topic<EpisodeStatsMsg>::Create(victim);
    ASSERT_TRUE(t.ok());
    auto r = Reader<EpisodeStatsMsg>::Create(victim, *t, run);
    ASSERT_TRUE(r.ok());
    run_all(*r);
  } else {
    auto t = Topic<TransitionMsg>::Create(victim);
    ASSERT_TRUE(t.ok());
    auto r = Reader<TransitionMsg>::Create(victim, *t, run);
    ASSERT_TRUE(r.ok());
    run_all(*r);
  }
}

TEST(DdsSecurity, ForgedEpisodeStatsNeverReachTheMonitor) { ExpectForgeryRefused("stats", "monitor", 6); }
TEST(DdsSecurity, ForgedTransitionsNeverReachTheLearner) { ExpectForgeryRefused("transition", "learner", 9); }

// (d) A flood, bounded in count and time, from a participant without a certificate.
TEST(DdsSecurity, FloodFromUnauthenticatedParticipantDeliversNothing) {
  const uint32_t domain = Domain(7);
  const std::string run = UniqueRunId("sec-d");
  Participant learner = Secured(domain, "learner");
  auto tt = Topic<TransitionMsg>::Create(learner);
  ASSERT_TRUE(tt.ok());
  auto transitions = Reader<TransitionMsg>::Create(learner, *tt, run);
  ASSERT_TRUE(transitions.ok());
  std::string log;
  int rc = -1;
  const AttackSpec flood{"transition", domain, run, "-", "", 20000, 2000, 0};
  EXPECT_EQ(ReceivedDuringAttack(*transitions, flood, &log, &rc), 0u) << log;
  EXPECT_EQ(rc, 0) << log;
}

// Control: the same attacker against an unsecured reader does get its forgery through.
TEST(DdsSecurity, WithoutSecurityTheForgeryArrives) {
  const uint32_t domain = Domain(8);
  const std::string run = UniqueRunId("sec-ctl");
  Result<Participant> p = Participant::Create({domain, ""});
  ASSERT_TRUE(p.ok());
  auto topic = Topic<PolicyWeightsMsg>::Create(*p);
  ASSERT_TRUE(topic.ok());
  auto reader = Reader<PolicyWeightsMsg>::Create(*p, *topic, run);
  ASSERT_TRUE(reader.ok());
  std::string log;
  int rc = -1;
  EXPECT_GT(ReceivedDuringAttack(*reader, {"weights", domain, run, "-", ""}, &log, &rc), 0u) << log;
}

}  // namespace
}  // namespace cemrrl::idl::testing

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--attacker") {
    return cemrrl::idl::testing::AttackerMain(argc, argv);
  }
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  std::error_code ec;
  if (rc == 0) std::filesystem::remove_all(cemrrl::idl::testing::TempRoot(), ec);
  return rc;
}
