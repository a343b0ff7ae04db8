// transport_bench: what the cemrrl_idl seam moves on this host (loopback.xml built in).
//   transport_bench inproc  [--seconds S]            writer thread -> reader thread
//   transport_bench xproc   [--seconds S]            writer here -> reader in a child process
//   transport_bench weights [--readers 4] [--xproc]  0.3 MB PolicyWeights push latency
// Transitions have the paper layout (3 robots x 79-float obs, 57-float joint obs and next
// joint obs, 3 x 2 actions, log-probs, rewards), are taken in batches of up to 256 and
// validated, so the numbers include conversion and validation. Compare with ddsperf at
// the same payload (see the printed command). Children are this program in sub modes.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "cemrrl/idl/endpoints.h"
#include "cemrrl/idl/validate.h"

extern char** environ;

namespace cemrrl::idl {
namespace {

EndpointOptions g_writer_opts, g_reader_opts;  // --writer-depth / --reader-depth / --batch
int g_flush_every = 1;                          // --batch N: Flush() after N writes

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
constexpr uint64_t kStopEpisode = UINT64_MAX;  // end-of-run marker on the transition topic

template <typename T>
T OrDie(Result<T> r, const char* what) {
  if (!r.ok()) {
    std::fprintf(stderr, "%s: %s\n", what, r.status().ToString().c_str());
    std::exit(1);
  }
  return std::move(r).value();
}

void OrDie(const Status& s, const char* what) {
  if (!s.ok()) {
    std::fprintf(stderr, "%s: %s\n", what, s.ToString().c_str());
    std::exit(1);
  }
}

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

ExpectedLayout Layout(const std::string& run) {
  ExpectedLayout l;
  l.run_id = run;
  l.num_robots = 3;
  l.obs_dim = 79;
  l.joint_obs_dim = 57;
  l.action_dim = 2;
  l.architectures = {0xBE7C4ull};
  return l;
}

std::vector<float> Fill(size_t n, float base) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = base + 0.01f * static_cast<float>(i % 97);
  return v;
}

TransitionMsg MakeTransition(const ExpectedLayout& l) {
  TransitionMsg m;
  m.run_id = l.run_id;
  m.actor_id = 1;
  StepMsg& s = m.step;
  s.obs = Fill(l.num_robots * l.obs_dim, 0.5f);
  s.joint_obs = Fill(l.joint_obs_dim, 0.25f);
  s.next_joint_obs = Fill(l.joint_obs_dim, 0.75f);
  s.action = Fill(l.num_robots * l.action_dim, -0.5f);
  s.log_prob = Fill(l.num_robots, -1.0f);
  s.reward_ext = Fill(l.num_robots, 0.1f);
  return m;
}

// CDR size of a mid-episode transition (4-byte aligned; u64 fields 8-aligned).
size_t PayloadBytes(const TransitionMsg& m) {
  const StepMsg& s = m.step;
  const size_t floats = s.obs.size() + s.joint_obs.size() + s.next_joint_obs.size() +
                        s.action.size() + s.log_prob.size() + s.reward_ext.size();
  const size_t run = (4 + m.run_id.size() + 1 + 3) / 4 * 4;
  // t, pad, policy_version, flags + pad, lengths[7], data length, the packed floats
  return run + 4 + 4 + 8 + 4 + 4 + 8 + 4 + 7 * 4 + 4 + floats * 4;
}

std::string Exe() { return "/proc/self/exe"; }

// Spawns this program with args; stdout to `out_fd` when >= 0.
// --security DIR / --encrypt: every participant secured with its role's identity (children
// inherit them through the environment).
std::string g_sec_dir;
bool g_encrypt = false;
SecurityOptions Sec(const char* identity) { return {g_sec_dir, identity, g_encrypt}; }

pid_t Spawn(std::vector<std::string> args, int out_fd = -1) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (out_fd >= 0) posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  std::vector<char*> argv;
  std::string exe = Exe();
  argv.push_back(exe.data());
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ) != 0) {
    std::perror("posix_spawn");
    std::exit(1);
  }
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int WaitChild(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

// ---- transition throughput ----

struct Counts {
  uint64_t samples = 0;
  double seconds = 0.0;
};

// Takes until the stop marker; counts valid samples from the first one to the marker.
Counts ConsumeTransitions(Reader<TransitionMsg>& reader, const std::string& run) {
  Validator validator(Layout(run));
  std::vector<TransitionMsg> batch;
  Counts counts;
  Clock::time_point first{};
  bool stop = false;
  while (!stop) {
    const size_t n = OrDie(reader.Take(&batch, 256, milliseconds(5000)), "take");
    if (n == 0) break;  // writer gone
    if (counts.samples == 0) first = Clock::now();
    for (const TransitionMsg& m : batch) stop = stop || m.episode_id == kStopEpisode;
    if (stop) batch.pop_back();  // the marker is the last sample of its writer
    validator.DropInvalid(&batch);
    counts.samples += batch.size();
  }
  counts.seconds = std::chrono::duration<double>(Clock::now() - first).count();
  return counts;
}

// Writes transitions for `seconds`, then the stop marker; returns the samples written.
uint64_t ProduceTransitions(Writer<TransitionMsg>& writer, const std::string& run,
                            double seconds) {
  TransitionMsg m = MakeTransition(Layout(run));
  const Clock::time_point end =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(seconds));
  uint64_t written = 0;
  while (Clock::now() < end) {
    for (int i = 0; i < 64; ++i) {
      m.step.t = static_cast<uint32_t>(written % 200);
      m.episode_id = written / 200;
      Status s = writer.Write(m);
      if (s.ok()) ++written;  // a timeout is back-pressure: retry
      if (written % g_flush_every == 0) writer.Flush();
    }
  }
  m.episode_id = kStopEpisode;
  while (!writer.Write(m).ok()) {
  }
  writer.Flush();
  return written;
}

void Report(const char* label, const Counts& c, size_t payload) {
  const double rate = static_cast<double>(c.samples) / c.seconds;
  std::printf("%s: %lu samples in %.2f s = %.0f samples/s, %.1f MB/s (payload %zu B)\n", label,
              static_cast<unsigned long>(c.samples), c.seconds, rate, rate * payload / 1e6,
              payload);
}

int RunInproc(uint32_t domain, double seconds) {
  const std::string run = "bench-inproc-" + std::to_string(getpid());
  if (!g_sec_dir.empty()) {
    // Cyclone 0.10.2 gives every secured participant of a process the first one's rights.
    std::fprintf(stderr, "inproc: DDS Security needs one identity per process; use xproc\n");
    return 2;
  }
  Participant p = OrDie(Participant::Create({domain, ""}), "participant");
  Participant q = OrDie(Participant::Create({domain, ""}), "participant");
  Topic<TransitionMsg> tp = OrDie(Topic<TransitionMsg>::Create(p), "topic");
  Topic<TransitionMsg> tq = OrDie(Topic<TransitionMsg>::Create(q), "topic");
  Reader<TransitionMsg> reader = OrDie(Reader<TransitionMsg>::Create(q, tq, run, g_reader_opts), "reader");
  Writer<TransitionMsg> writer = OrDie(Writer<TransitionMsg>::Create(p, tp, run, g_writer_opts), "writer");
  OrDie(writer.WaitForReaders(1, milliseconds(5000)), "match");
  Counts counts;
  std::thread consumer([&] { counts = ConsumeTransitions(reader, run); });
  ProduceTransitions(writer, run, seconds);
  consumer.join();
  Report("inproc transition", counts, PayloadBytes(MakeTransition(Layout(run))));
  return 0;
}

int RunSub(uint32_t domain, const std::string& run) {
  Participant p = OrDie(Participant::Create({domain, "", Sec("learner")}), "participant");
  Topic<TransitionMsg> t = OrDie(Topic<TransitionMsg>::Create(p), "topic");
  Reader<TransitionMsg> reader = OrDie(Reader<TransitionMsg>::Create(p, t, run, g_reader_opts), "reader");
  Report("xproc transition (reader process)", ConsumeTransitions(reader, run),
         PayloadBytes(MakeTransition(Layout(run))));
  return 0;
}

int RunXproc(uint32_t domain, double seconds) {
  const std::string run = "bench-xproc-" + std::to_string(getpid());
  Participant p = OrDie(Participant::Create({domain, "", Sec("actor")}), "participant");
  Topic<TransitionMsg> t = OrDie(Topic<TransitionMsg>::Create(p), "topic");
  Writer<TransitionMsg> writer = OrDie(Writer<TransitionMsg>::Create(p, t, run, g_writer_opts), "writer");
  const pid_t child = Spawn({"sub", "--domain", std::to_string(domain), "--run", run,
                             "--reader-depth", std::to_string(g_reader_opts.max_samples),
                             "--coalesce-us", std::to_string(g_reader_opts.coalesce.count())});
  OrDie(writer.WaitForReaders(1, milliseconds(10000)), "match");
  ProduceTransitions(writer, run, seconds);
  return WaitChild(child);
}

// ---- weight push ----

// Receives weights until `pushes` arrived or 3 s pass without any (keep-last 1 lets a
// newer push supersede one a slow reader had not taken yet). The publisher puts its
// steady_clock ns in `version` (increasing, so a fair version); returns
// (version, publish -> validated here in us) pairs.
std::vector<std::pair<uint64_t, double>> ReceiveWeights(Reader<PolicyWeightsMsg>& reader,
                                                        const std::string& run, int pushes) {
  Validator validator(Layout(run));
  std::vector<PolicyWeightsMsg> batch;
  std::vector<std::pair<uint64_t, double>> got;
  while (static_cast<int>(got.size()) < pushes) {
    const size_t n = OrDie(reader.Take(&batch, 1, milliseconds(3000)), "take weights");
    if (n == 0) break;
    if (!validator.Accept(batch[0])) continue;
    const double us = static_cast<double>(NowNs() - static_cast<int64_t>(batch[0].version)) / 1e3;
    got.emplace_back(batch[0].version, us);
  }
  return got;
}

int RunWeightsSub(uint32_t domain, const std::string& run, int pushes) {
  Participant p = OrDie(Participant::Create({domain, "", Sec("actor")}), "participant");
  Topic<PolicyWeightsMsg> t = OrDie(Topic<PolicyWeightsMsg>::Create(p), "topic");
  Reader<PolicyWeightsMsg> reader = OrDie(Reader<PolicyWeightsMsg>::Create(p, t, run), "reader");
  for (const auto& [version, us] : ReceiveWeights(reader, run, pushes)) {
    std::printf("%lu %.1f ", static_cast<unsigned long>(version), us);
  }
  std::printf("\n");
  return 0;
}

std::vector<std::pair<uint64_t, double>> ParseLine(const std::string& line) {
  std::vector<std::pair<uint64_t, double>> pairs;
  std::vector<double> v;
  size_t pos = 0;
  while (pos < line.size()) {
    size_t used = 0;
    try {
      v.push_back(std::stod(line.substr(pos), &used));
    } catch (...) {
      break;
    }
    pos += used;
  }
  for (size_t i = 0; i + 1 < v.size(); i += 2) {
    pairs.emplace_back(static_cast<uint64_t>(v[i]), v[i + 1]);
  }
  return pairs;
}

std::string ReadAll(int fd) {
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fd, buf, sizeof(buf))) > 0) out.append(buf, static_cast<size_t>(n));
  return out;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

// Publishes `pushes` weight sets, 50 ms apart (keep-last 1 must not overwrite), and
// reports when the slowest of `readers` readers had each.
int RunWeights(uint32_t domain, int readers, int pushes, size_t params, bool xproc) {
  const std::string run = "bench-weights-" + std::to_string(getpid());
  const ExpectedLayout l = Layout(run);
  if (!g_sec_dir.empty() && !xproc) {
    std::fprintf(stderr, "weights: DDS Security needs one identity per process; add --xproc\n");
    return 2;
  }
  Participant p = OrDie(Participant::Create({domain, "", Sec("learner")}), "participant");
  Topic<PolicyWeightsMsg> t = OrDie(Topic<PolicyWeightsMsg>::Create(p), "topic");
  Writer<PolicyWeightsMsg> writer = OrDie(Writer<PolicyWeightsMsg>::Create(p, t, run), "writer");
  std::vector<std::vector<std::pair<uint64_t, double>>> per_reader(readers);
  std::vector<pid_t> children;
  std::vector<int> pipes;
  std::vector<std::thread> threads;
  std::vector<Reader<PolicyWeightsMsg>> local;
  for (int i = 0; i < readers; ++i) {
    if (xproc) {
      int fds[2];
      if (pipe(fds) != 0) return 1;
      children.push_back(Spawn({"weights-sub", "--domain", std::to_string(domain), "--run", run,
                                "--pushes", std::to_string(pushes)},
                               fds[1]));
      close(fds[1]);
      pipes.push_back(fds[0]);
    } else {
      local.push_back(OrDie(Reader<PolicyWeightsMsg>::Create(p, t, run), "reader"));
    }
  }
  for (int i = 0; i < static_cast<int>(local.size()); ++i) {
    threads.emplace_back([&, i] { per_reader[i] = ReceiveWeights(local[i], run, pushes); });
  }
  OrDie(writer.WaitForReaders(readers, milliseconds(10000)), "match readers");
  std::this_thread::sleep_for(milliseconds(200));
  PolicyWeightsMsg w;
  w.run_id = run;
  w.architecture = l.architectures[0];
  for (uint32_t r = 0; r < l.num_robots; ++r) w.robot_params.push_back(Fill(params, 0.1f * r));
  std::vector<double> write_us;
  std::vector<uint64_t> versions;
  for (int k = 0; k < pushes; ++k) {
    w.version = static_cast<uint64_t>(NowNs());
    versions.push_back(w.version);
    w.checksum = WeightsChecksum(w);  // part of the publisher's cost, as in a learner
    OrDie(writer.Write(w), "write weights");
    write_us.push_back(static_cast<double>(NowNs() - static_cast<int64_t>(w.version)) / 1e3);
    std::this_thread::sleep_for(milliseconds(50));
  }
  for (std::thread& th : threads) th.join();
  for (size_t i = 0; i < pipes.size(); ++i) {
    per_reader[i] = ParseLine(ReadAll(pipes[i]));
    close(pipes[i]);
    WaitChild(children[i]);
  }
  // Per push every reader got: when the slowest had it. Versions parse back through a
  // double, so match them to the published ones within 1 us.
  std::vector<double> all_have;
  int superseded = 0;
  for (uint64_t version : versions) {
    double worst = 0.0;
    bool everyone = true;
    for (const auto& r : per_reader) {
      auto it = std::find_if(r.begin(), r.end(), [&](const auto& p) {
        return std::abs(static_cast<double>(p.first) - static_cast<double>(version)) < 1e3;
      });
      if (it == r.end()) {
        everyone = false;
        break;
      }
      worst = std::max(worst, it->second);
    }
    if (everyone) all_have.push_back(worst);
    superseded += everyone ? 0 : 1;
  }
  if (all_have.empty()) {
    std::fprintf(stderr, "no push reached every reader\n");
    return 1;
  }
  const double mb = 4.0 * static_cast<double>(params * l.num_robots) / 1e6;
  std::printf("weights %.2f MB to %d %s readers, %d pushes (%d superseded by the next): "
              "all readers have it after median %.2f ms, p90 %.2f ms, max %.2f ms; "
              "dds_write+checksum median %.2f ms\n",
              mb, readers, xproc ? "cross-process" : "in-process", pushes, superseded,
              Percentile(all_have, 0.5) / 1e3, Percentile(all_have, 0.9) / 1e3,
              Percentile(all_have, 1.0) / 1e3, Percentile(write_us, 0.5) / 1e3);
  return 0;
}

}  // namespace
}  // namespace cemrrl::idl

int main(int argc, char** argv) {
  CLI::App app{"CEMRRL DDS transport benchmark (loopback.xml)"};
  app.require_subcommand(1);
  using namespace cemrrl::idl;
  uint32_t domain = 10;
  double seconds = 5.0;
  std::string run;
  int readers = 4, pushes = 20;
  size_t params = 25000;  // per robot: 3 x 25000 floats = 0.3 MB
  bool xproc = false;
  int64_t coalesce_us = 0;
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--security", g_sec_dir, "DDS Security folder (cemrrl security init)");
  app.add_flag("--encrypt", g_encrypt, "with --security: encrypted governance");
  CLI::App* inproc = app.add_subcommand("inproc", "transition throughput, threads");
  CLI::App* xp = app.add_subcommand("xproc", "transition throughput, two processes");
  CLI::App* sub = app.add_subcommand("sub", "(child) transition reader");
  CLI::App* weights = app.add_subcommand("weights", "weight push latency");
  CLI::App* wsub = app.add_subcommand("weights-sub", "(child) weights reader");
  for (CLI::App* c : {inproc, xp}) {
    c->add_option("--seconds", seconds)->capture_default_str();
    c->add_option("--writer-depth", g_writer_opts.max_samples, "0 = topic default");
    c->add_option("--batch", g_flush_every, "batch writes, Flush() every N (1 = unbatched)");
  }
  for (CLI::App* c : {inproc, xp, sub}) {
    c->add_option("--reader-depth", g_reader_opts.max_samples, "0 = topic default");
    c->add_option("--coalesce-us", coalesce_us, "reader coalescing (EndpointOptions)");
  }
  for (CLI::App* c : {sub, wsub}) {
    c->add_option("--run", run)->required();
    c->add_option("--domain", domain);
  }
  for (CLI::App* c : {weights, wsub}) c->add_option("--pushes", pushes)->capture_default_str();
  weights->add_option("--readers", readers)->capture_default_str();
  weights->add_option("--params", params, "floats per robot")->capture_default_str();
  weights->add_flag("--xproc", xproc, "readers in child processes");
  CLI11_PARSE(app, argc, argv);
  if (!g_sec_dir.empty()) {
    setenv("CEMRRL_BENCH_SECURITY", g_sec_dir.c_str(), 1);
    setenv("CEMRRL_BENCH_ENCRYPT", g_encrypt ? "1" : "0", 1);
  } else if (const char* d = std::getenv("CEMRRL_BENCH_SECURITY")) {
    g_sec_dir = d;
    const char* e = std::getenv("CEMRRL_BENCH_ENCRYPT");
    g_encrypt = e != nullptr && std::string(e) == "1";
  }
  g_writer_opts.batch_writes = g_flush_every > 1;
  g_reader_opts.coalesce = std::chrono::microseconds(coalesce_us);
  if (*inproc) return RunInproc(domain, seconds);
  if (*xp) return RunXproc(domain, seconds);
  if (*sub) return RunSub(domain, run);
  if (*weights) return RunWeights(domain, readers, pushes, params, xproc);
  return RunWeightsSub(domain, run, pushes);
}
