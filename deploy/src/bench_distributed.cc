// `cemrrl bench distributed`: the distributed runtime end to end, with real processes.
//   push     latency from publishing a policy version (paper-size weights) until all K
//            actor processes act with it: the probe is the weights writer and the only
//            transition reader; actors swap at the next step (weight_swap STEP), so the
//            first transition carrying version v marks "acting with v".
//   scaling  env steps/s collected with 1, 2, 4, 8 actor processes (throughput mode, lag
//            gate lifted), measured from metrics.csv after a warm-up third of the run.
//   e2e      training episodes/s and env steps/s (= intrinsic updates/s): distributed
//            faithful run (launcher) vs `train --inproc`, in pairs, with medians and ratios
//            and optionally CPU seconds per process and thread (/proc sampling).
// --security off,sign,encrypt runs the chosen suites once per DDS Security mode (a
// throwaway security folder) and ends with the cost of each mode relative to "off".
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <signal.h>
#include <unistd.h>

#include "bench_suites.h"
#include "bench_threads.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/security.h"
#include "cemrrl/idl/validate.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/run/util.h"
#include "cemrrl/run/launcher.h"
#include "cemrrl/run/launcher_process.h"

namespace cemrrl::deploy {

using run::ChildProcess;
using run::ExitInfo;
using run::LaunchOptions;
using run::ParseIntList;
using run::ReportError;
using run::RunDistributedTrain;
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct DistBenchOptions {
  std::string what = "all";  // push | scaling | e2e | all
  std::string config = "deploy/configs/default.pbtxt";
  int actors = 4;            // push
  int pushes = 20;
  std::string actor_counts = "1,2,4,8";
  double seconds = 12;       // per scaling point
  int episodes = 150;        // e2e
  int pairs = 1;             // e2e: (distributed, inproc) pairs
  bool threads = false;      // e2e: print CPU by thread
  bool keep = false;         // e2e: keep the run directories (process logs)
  int domain = 90;
  std::string security = "off";  // comma list of off | sign | encrypt
  // Set per mode by the driver; results read back by it.
  std::string sec_dir;
  bool encrypt = false;
  double push_median_ms = 0, push_write_ms = 0;
  std::map<int, double> scaling_sps;
};

// What a child process of the benchmark needs for the current security mode.
std::vector<std::string> SecurityArgs(const DistBenchOptions& o) {
  if (o.sec_dir.empty()) return {};
  return {"--security", o.sec_dir, "--set",
          std::string("distributed.security.encrypt=") + (o.encrypt ? "true" : "false")};
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1) + 0.5)];
}

fs::path BenchDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("cemrrl_bench_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Paper-size weights of the config's actor (the initial policy's values).
Result<idl::PolicyWeightsMsg> MakeWeights(const proto::RunConfig& c, const std::string& run) {
  CEMRRL_ASSIGN_OR_RETURN(learner::TrainOptions train, learner::MakeTrainOptions(c));
  idl::PolicyWeightsMsg w;
  w.run_id = run;
  for (int r = 0; r < nn::kRobots; ++r) {
    const nn::Policy p(train.actor, 1000 + r);
    w.architecture = p.fingerprint();
    w.robot_params.emplace_back(p.values().begin(), p.values().end());
  }
  return w;
}

std::vector<ChildProcess> SpawnActors(const DistBenchOptions& o, const std::string& run,
                                      const fs::path& dir) {
  std::vector<ChildProcess> actors;
  for (int a = 0; a < o.actors; ++a) {
    Result<ChildProcess> p = ChildProcess::Spawn(
        [&] {
          std::vector<std::string> argv = {
              "/proc/self/exe", "actor", "--config", fs::absolute(o.config).string(),
              "--actor-id", std::to_string(a), "--run-id", run, "--until-stopped", "--set",
              "distributed.num_actors=" + std::to_string(o.actors), "--set",
              "distributed.domain_id=" + std::to_string(o.domain), "--set",
              "distributed.weight_swap=STEP", "--set", "distributed.max_policy_lag=1000000",
              // The probe never acknowledges episodes: with a resend window the actors
              // would hold their envs after 64 episodes and the pushes would go unseen.
              "--set", "distributed.resend_window_episodes=0"};
          for (const std::string& s : SecurityArgs(o)) argv.push_back(s);
          return argv;
        }(),
        {}, (dir / ("actor-" + std::to_string(a) + ".log")).string());
    if (p.ok()) actors.push_back(std::move(*p));
  }
  return actors;
}

// Takes transitions until every actor sent one with policy_version >= v (or timeout).
bool WaitAllActing(idl::Reader<idl::TransitionMsg>& rx, int actors, uint64_t v, milliseconds timeout) {
  std::vector<idl::TransitionMsg> batch;
  std::set<uint32_t> acting;
  const Clock::time_point deadline = Clock::now() + timeout;
  while (static_cast<int>(acting.size()) < actors && Clock::now() < deadline) {
    Result<size_t> n = rx.Take(&batch, 4096, milliseconds(1));
    if (!n.ok()) return false;
    for (const idl::TransitionMsg& t : batch) {
      if (t.step.policy_version >= v) acting.insert(t.actor_id);
    }
  }
  return static_cast<int>(acting.size()) >= actors;
}

// Reads actor statuses until every actor says it holds version >= v (or timeout). An actor
// writes one the moment it takes new weights, so this is delivery + verification + staging,
// without the step and the transition's trip back.
bool WaitAllStaged(idl::Reader<idl::StatusMsg>& rx, int actors, uint64_t v, milliseconds timeout) {
  std::vector<idl::StatusMsg> batch;
  std::set<std::string> staged;
  const Clock::time_point deadline = Clock::now() + timeout;
  while (static_cast<int>(staged.size()) < actors && Clock::now() < deadline) {
    Result<size_t> n = rx.Take(&batch, 256, milliseconds(1));
    if (!n.ok()) return false;
    for (const idl::StatusMsg& s : batch) {
      if (s.role == "actor" && s.policy_version >= v) staged.insert(s.process_id);
    }
  }
  return static_cast<int>(staged.size()) >= actors;
}

// The probe: the weights writer and the (only) transition reader of the run.
struct PushEndpoints {
  idl::Participant p;
  idl::Topic<idl::PolicyWeightsMsg> wt;
  idl::Topic<idl::TransitionMsg> tt;
  idl::Topic<idl::StatusMsg> st;
  idl::Writer<idl::PolicyWeightsMsg> tx;
  idl::Reader<idl::TransitionMsg> rx;
  idl::Reader<idl::StatusMsg> status;
};

Result<std::unique_ptr<PushEndpoints>> OpenPush(const DistBenchOptions& o, const std::string& run) {
  // The probe plays the learner: the weights writer and transition reader are its grant.
  CEMRRL_ASSIGN_OR_RETURN(idl::Participant p,
                          idl::Participant::Create({static_cast<uint32_t>(o.domain), "",
                                                    {o.sec_dir, "learner", o.encrypt}}));
  CEMRRL_ASSIGN_OR_RETURN(auto wt, idl::Topic<idl::PolicyWeightsMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto tt, idl::Topic<idl::TransitionMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto st, idl::Topic<idl::StatusMsg>::Create(p));
  CEMRRL_ASSIGN_OR_RETURN(auto tx, idl::Writer<idl::PolicyWeightsMsg>::Create(p, wt, run));
  CEMRRL_ASSIGN_OR_RETURN(auto rx, idl::Reader<idl::TransitionMsg>::Create(p, tt, run));
  CEMRRL_ASSIGN_OR_RETURN(auto status, idl::Reader<idl::StatusMsg>::Create(p, st, run));
  return std::unique_ptr<PushEndpoints>(new PushEndpoints{
      std::move(p), std::move(wt), std::move(tt), std::move(st), std::move(tx), std::move(rx),
      std::move(status)});
}

int RunPush(DistBenchOptions& o) {
  Result<proto::RunConfig> c = idl::LoadConfig(o.config);
  if (!c.ok()) return ReportError("bench distributed", c.status());
  const std::string run = "bench-push-" + std::to_string(::getpid());
  Result<idl::PolicyWeightsMsg> w = MakeWeights(*c, run);
  if (!w.ok()) return ReportError("bench distributed", w.status());
  Result<std::unique_ptr<PushEndpoints>> ends = OpenPush(o, run);
  if (!ends.ok()) return ReportError("bench distributed", ends.status());
  idl::Writer<idl::PolicyWeightsMsg>& tx = (*ends)->tx;
  idl::Reader<idl::TransitionMsg>& rx = (*ends)->rx;
  w->version = 0;
  w->checksum = idl::WeightsChecksum(*w);
  (void)tx.Write(*w);
  const fs::path dir = BenchDir("push");
  std::vector<ChildProcess> actors = SpawnActors(o, run, dir);
  if (!WaitAllActing(rx, o.actors, 0, milliseconds(30000))) {
    return ReportError("bench distributed", Unavailable("actors did not start (logs in " + dir.string() + ")"));
  }
  std::vector<double> latency, write_ms, staged_ms;
  // Every other push is timed to the actors' statuses, the others to their transitions: the
  // two probes must not wait on each other (a status waiting unread while the transition
  // probe drains, or the reverse, would count the probe's own delay).
  for (int v = 1; v <= o.pushes; ++v) {
    w->version = static_cast<uint64_t>(v);
    w->checksum = idl::WeightsChecksum(*w);
    const bool by_status = v % 2 == 0;
    const Clock::time_point t0 = Clock::now();
    (void)tx.Write(*w);
    const Clock::time_point t1 = Clock::now();
    if (by_status) {
      if (WaitAllStaged((*ends)->status, o.actors, w->version, milliseconds(5000))) {
        staged_ms.push_back(Ms(Clock::now() - t0));
      }
    } else if (WaitAllActing(rx, o.actors, w->version, milliseconds(5000))) {
      latency.push_back(Ms(Clock::now() - t0));
    }
    write_ms.push_back(Ms(t1 - t0));
    WaitAllActing(rx, 1 << 20, UINT64_MAX, milliseconds(50));  // keep draining between pushes
  }
  for (ChildProcess& a : actors) a.Signal(SIGTERM);
  for (ChildProcess& a : actors) a.StopWithin(milliseconds(5000));
  size_t floats = 0;
  for (const auto& r : w->robot_params) floats += r.size();
  std::printf("\n### Weight push latency (%d actor processes, %zu floats = %.2f MB per version)\n\n"
              "| until | pushes ok | median ms | p90 ms | max ms | writer blocked median ms |\n"
              "|---|---|---|---|---|---|\n"
              "| every actor staged it (its status) | %zu/%d | %.2f | %.2f | %.2f | %.2f |\n"
              "| every actor acted with it (a transition back) | %zu/%d | %.2f | %.2f | %.2f | %.2f |\n",
              o.actors, floats, floats * 4.0 / 1e6, staged_ms.size(), o.pushes / 2,
              Percentile(staged_ms, 0.5), Percentile(staged_ms, 0.9), Percentile(staged_ms, 1.0),
              Percentile(write_ms, 0.5), latency.size(), o.pushes - o.pushes / 2,
              Percentile(latency, 0.5), Percentile(latency, 0.9), Percentile(latency, 1.0),
              Percentile(write_ms, 0.5));
  o.push_median_ms = Percentile(latency, 0.5);
  o.push_write_ms = Percentile(write_ms, 0.5);
  fs::remove_all(dir);
  return latency.empty() ? 1 : 0;
}

// Reads a launcher run: env steps/s over the last two thirds of metrics.csv.
double CollectedStepsPerSecond(const fs::path& run_dir) {
  std::ifstream in(run_dir / "metrics.csv");
  std::string line;
  std::getline(in, line);
  auto split = [](const std::string& l) {
    std::stringstream ss(l);
    std::vector<std::string> cells;
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    return cells;
  };
  const std::vector<std::string> header = split(line);
  const auto column = [&](const char* name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t wall = column("wall_seconds"), steps_col = column("steps");
  std::vector<std::pair<double, long>> rows;  // wall_seconds, steps
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    if (cells.size() > std::max(wall, steps_col)) {
      rows.emplace_back(std::stod(cells[wall]), std::stol(cells[steps_col]));
    }
  }
  // Joined rows are written as the learner ingests, not quite in wall-time order.
  std::sort(rows.begin(), rows.end());
  if (rows.size() < 4) return 0;
  const double t_begin = rows.back().first / 3.0;
  long steps = 0;
  double first = -1;
  for (const auto& [t, s] : rows) {
    if (t < t_begin) continue;
    if (first < 0) first = t; else steps += s;
  }
  const double span = rows.back().first - first;
  return span > 0 ? steps / span : 0;
}

std::map<std::string, std::string> Summary(const fs::path& run_dir) {
  std::map<std::string, std::string> kv;
  std::ifstream in(run_dir / "summary.txt");
  for (std::string line; std::getline(in, line);) {
    const size_t eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}

// Sum over "status.<who>.<pid><suffix>" entries of a summary.
double SumStatus(const std::map<std::string, std::string>& s, const std::string& who,
                 const std::string& suffix) {
  double sum = 0;
  const std::string prefix = "status." + who + ".";
  for (const auto& [key, v] : s) {
    if (key.rfind(prefix, 0) == 0 && key.size() > suffix.size() &&
        key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        key.find('.', prefix.size()) == key.size() - suffix.size()) {
      sum += std::stod(v);
    }
  }
  return sum;
}

LaunchOptions BaseLaunch(const DistBenchOptions& o, const fs::path& dir, const std::string& run) {
  LaunchOptions l;
  l.config_path = o.config;
  l.run_id = run;
  l.runs_dir = dir.string();
  l.domain_id = o.domain;
  l.eval_episodes = 0;
  l.security = o.sec_dir;
  if (!o.sec_dir.empty()) {
    l.overrides.push_back(std::string("distributed.security.encrypt=") + (o.encrypt ? "true" : "false"));
  }
  return l;
}

int RunScaling(DistBenchOptions& o) {
  Result<std::vector<int>> counts = ParseIntList(o.actor_counts, "--actor-counts");
  if (!counts.ok()) return ReportError("bench distributed", counts.status());
  const fs::path dir = BenchDir("scaling");
  std::printf("\n### Collected env steps/s vs actor processes (throughput mode, %.0f s each)\n\n"
              "| actor processes | env steps/s | episodes | intrinsic updates / step |\n"
              "|---|---|---|---|\n", o.seconds);
  for (int k : *counts) {
    const std::string run = "bench-scale-" + std::to_string(k) + "-" + std::to_string(::getpid());
    LaunchOptions l = BaseLaunch(o, dir, run);
    l.num_actors = k;
    l.episodes = 10000000;
    l.max_seconds = o.seconds;
    l.overrides.push_back("distributed.mode=THROUGHPUT");
    l.overrides.push_back("distributed.max_policy_lag=1000000");
    if (RunDistributedTrain(l) != 0) return 1;
    const auto s = Summary(dir / run);
    const double updates = SumStatus(s, "learner-intrinsic", ".updates");
    const double env_steps = s.count("env_steps") ? std::stod(s.at("env_steps")) : 0;
    o.scaling_sps[k] = CollectedStepsPerSecond(dir / run);
    std::printf("| %d | %.0f | %s | %.3f |\n", k, o.scaling_sps[k],
                s.count("episodes") ? s.at("episodes").c_str() : "?",
                env_steps > 0 ? updates / env_steps : 0.0);
    std::fflush(stdout);
  }
  fs::remove_all(dir);
  return 0;
}

// Env steps of a `train --inproc` metrics.csv (column "steps").
long InprocSteps(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  long steps = 0;
  while (std::getline(in, line)) {
    const size_t a = line.find(','), b = line.find(',', a + 1);
    if (a != std::string::npos && b != std::string::npos) steps += std::stol(line.substr(a + 1, b - a - 1));
  }
  return steps;
}

struct E2eRun {
  double wall_s = 0, episodes = 0, steps = 0, updates = 0;
  std::string note, threads;
  bool ok = false;
  double eps() const { return wall_s > 0 ? episodes / wall_s : 0; }
  double sps() const { return wall_s > 0 ? steps / wall_s : 0; }
};

// One distributed faithful run through the launcher (wall time includes process start and
// the drain until every produced episode is ingested), with per-thread CPU.
E2eRun RunDistributedOnce(const DistBenchOptions& o, const fs::path& dir, int pair) {
  const std::string run = "bench-e2e-" + std::to_string(::getpid()) + "-" + std::to_string(pair);
  LaunchOptions l = BaseLaunch(o, dir, run);
  l.episodes = o.episodes;
  E2eRun r;
  ThreadCpuSampler cpu;
  const Clock::time_point t0 = Clock::now();
  r.ok = RunDistributedTrain(l) == 0;
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  cpu.Stop();
  r.threads = cpu.Table(r.wall_s);
  const auto s = Summary(dir / run);
  r.episodes = SumStatus(s, "learner-ac", ".episodes");
  r.updates = SumStatus(s, "learner-intrinsic", ".updates");
  r.steps = SumStatus(s, "learner-intrinsic", ".steps");
  r.note = std::to_string(static_cast<long>(r.episodes)) + " episodes ingested, " +
           std::to_string(static_cast<long>(r.updates)) + " intrinsic updates";
  return r;
}

E2eRun RunInprocOnce(const DistBenchOptions& o, const fs::path& dir, int pair) {
  E2eRun r;
  const fs::path out = dir / ("inproc-" + std::to_string(pair));
  ThreadCpuSampler cpu;
  const Clock::time_point t0 = Clock::now();
  Result<ChildProcess> inproc = ChildProcess::Spawn(
      {"/proc/self/exe", "train", "--inproc", "--config", fs::absolute(o.config).string(),
       "--episodes", std::to_string(o.episodes), "--eval-episodes", "0", "--out", out.string()},
      {}, (dir / ("inproc-" + std::to_string(pair) + ".log")).string());
  if (!inproc.ok()) {
    r.note = inproc.status().ToString();
    return r;
  }
  const ExitInfo info = inproc->StopWithin(std::chrono::minutes(30));
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  cpu.Stop();
  r.threads = cpu.Table(r.wall_s);
  r.ok = info.clean();
  r.episodes = o.episodes;
  r.steps = static_cast<double>(InprocSteps(out / "metrics.csv"));
  r.note = info.ToString();
  return r;
}

double Median(std::vector<double> v) { return v.empty() ? 0 : Percentile(std::move(v), 0.5); }

// Pairs of (distributed, in-process) runs back to back; per-pair rows, medians and ratios.
int RunE2e(const DistBenchOptions& o) {
  const fs::path dir = BenchDir("e2e");
  Result<proto::RunConfig> c = idl::LoadConfig(o.config);
  const int actors = c.ok() ? c->distributed().num_actors() : -1;
  std::printf("\n### End to end: distributed faithful (launcher, %d actors) vs train --inproc, "
              "same config (%s), %d episodes each, %d pairs\n\n"
              "| pair | mode | wall s | episodes/s | env steps/s | note |\n|---|---|---|---|---|---|\n",
              actors, o.config.c_str(), o.episodes, o.pairs);
  std::fflush(stdout);
  std::vector<double> d_eps, d_sps, i_eps, i_sps, r_eps, r_sps;
  bool ok = true;
  for (int p = 0; p < o.pairs; ++p) {
    const E2eRun d = RunDistributedOnce(o, dir, p);
    const E2eRun i = RunInprocOnce(o, dir, p);
    ok = ok && d.ok && i.ok;
    std::printf("| %d | distributed | %.1f | %.2f | %.0f | %s |\n| %d | inproc | %.1f | %.2f | %.0f | %s |\n",
                p, d.wall_s, d.eps(), d.sps(), d.note.c_str(), p, i.wall_s, i.eps(), i.sps(),
                i.note.c_str());
    if (o.threads) {
      std::printf("\nCPU by thread, distributed pair %d:\n\n%s\nCPU by thread, inproc pair %d:\n\n%s\n",
                  p, d.threads.c_str(), p, i.threads.c_str());
    }
    std::fflush(stdout);
    d_eps.push_back(d.eps());
    d_sps.push_back(d.sps());
    i_eps.push_back(i.eps());
    i_sps.push_back(i.sps());
    r_eps.push_back(i.eps() > 0 ? d.eps() / i.eps() : 0);
    r_sps.push_back(i.sps() > 0 ? d.sps() / i.sps() : 0);
  }
  std::printf("\n| median of %d pairs | distributed | inproc | ratio (median of pair ratios) |\n"
              "|---|---|---|---|\n| episodes/s | %.2f | %.2f | %.2fx |\n"
              "| env steps/s (= intrinsic updates/s) | %.0f | %.0f | %.2fx |\n",
              o.pairs, Median(d_eps), Median(i_eps), Median(r_eps), Median(d_sps), Median(i_sps),
              Median(r_sps));
  if (o.keep) {
    std::printf("\nrun directories kept in %s\n", dir.c_str());
  } else {
    fs::remove_all(dir);
  }
  return ok ? 0 : 1;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<DistBenchOptions>();
  sub->add_option("--what", o->what, "push, scaling, e2e or all")
      ->capture_default_str()
      ->check(CLI::IsMember({"push", "scaling", "e2e", "all"}));
  sub->add_option("--config", o->config, "Run configuration")->capture_default_str();
  sub->add_option("--actors", o->actors, "push: actor processes")->capture_default_str();
  sub->add_option("--pushes", o->pushes, "push: versions published")->capture_default_str();
  sub->add_option("--actor-counts", o->actor_counts, "scaling: actor process counts")
      ->capture_default_str();
  sub->add_option("--seconds", o->seconds, "scaling: seconds per point")->capture_default_str();
  sub->add_option("--episodes", o->episodes, "e2e: episodes per mode")->capture_default_str();
  sub->add_option("--pairs", o->pairs, "e2e: (distributed, inproc) pairs")->capture_default_str();
  sub->add_flag("--threads", o->threads, "e2e: print CPU seconds by process and thread");
  sub->add_flag("--keep", o->keep, "e2e: keep the run directories and process logs");
  sub->add_option("--domain", o->domain, "DDS domain id")->capture_default_str();
  sub->add_option("--security", o->security,
                  "DDS Security modes to run, comma separated: off, sign, encrypt (a "
                  "throwaway security folder; ratios to off at the end)")
      ->capture_default_str();
  return [o] {
    std::printf("<!-- cemrrl bench distributed --what %s --config %s --security %s; %s -->\n",
                o->what.c_str(), o->config.c_str(), o->security.c_str(),
                MachineDescription().c_str());
    std::vector<std::string> modes;
    std::stringstream ss(o->security);
    for (std::string m; std::getline(ss, m, ',');) {
      if (m != "off" && m != "sign" && m != "encrypt") {
        return ReportError("bench distributed", InvalidArgument("--security '" + m +
                                                                "': expected off, sign or encrypt"));
      }
      modes.push_back(m);
    }
    const fs::path sec = BenchDir("security");
    if (Status st = idl::CreateSecurityDir({(sec / "ca").string()}); !st.ok()) {
      return ReportError("bench distributed", st);
    }
    struct Row {
      std::string mode;
      double push_ms, write_ms;
      std::map<int, double> sps;
    };
    std::vector<Row> rows;
    int rc = 0;
    for (const std::string& m : modes) {
      o->sec_dir = m == "off" ? "" : (sec / "ca").string();
      o->encrypt = m == "encrypt";
      o->push_median_ms = o->push_write_ms = 0;
      o->scaling_sps.clear();
      if (modes.size() > 1) std::printf("\n## DDS Security: %s\n", m.c_str());
      if (o->what == "push" || o->what == "all") rc |= RunPush(*o);
      if (o->what == "scaling" || o->what == "all") rc |= RunScaling(*o);
      if (o->what == "e2e" || o->what == "all") rc |= RunE2e(*o);
      rows.push_back({m, o->push_median_ms, o->push_write_ms, o->scaling_sps});
    }
    if (rows.size() > 1 && rows.front().mode == "off") {
      const Row& base = rows.front();
      std::printf("\n### DDS Security cost (ratio to off, same session)\n\n"
                  "| mode | push median ms | ratio | writer blocked ms | ratio |");
      for (const auto& [k, v] : base.sps) std::printf(" steps/s %d actors | ratio |", k);
      std::printf("\n|---|---|---|---|---|");
      for (size_t i = 0; i < base.sps.size(); ++i) std::printf("---|---|");
      std::printf("\n");
      auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
      for (const Row& r : rows) {
        std::printf("| %s | %.2f | %.2fx | %.2f | %.2fx |", r.mode.c_str(), r.push_ms,
                    ratio(r.push_ms, base.push_ms), r.write_ms, ratio(r.write_ms, base.write_ms));
        for (const auto& [k, v] : base.sps) {
          const double x = r.sps.count(k) ? r.sps.at(k) : 0;
          std::printf(" %.0f | %.2fx |", x, ratio(x, v));
        }
        std::printf("\n");
      }
    }
    fs::remove_all(sec);
    return rc;
  };
}

const BenchSuiteRegistrar kSuite{"distributed",
                                 "Distributed runtime: weight push latency, actor scaling, "
                                 "distributed vs in-process episodes/s",
                                 &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
