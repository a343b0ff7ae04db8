#include "cemrrl/run/train_seeds.h"

#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "cemrrl/base/logging.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/run/util.h"
#include "cemrrl/run/eval_methods.h"
#include "cemrrl/run/eval_table.h"
#include "cemrrl/run/launcher_eval.h"
#include "cemrrl/run/launcher_process.h"
#include "cemrrl/run/run_folder.h"

namespace cemrrl::run {
namespace {

using Clock = std::chrono::steady_clock;

// Where eval.seed_offset and train.validation_seed start by default (docs/behaviour.md §6).
constexpr uint64_t kFirstHeldOutSeed = 1'000'000'000;

std::atomic<bool> g_stop{false};

void OnSeedsStopSignal(int) { g_stop.store(true); }  // signal-safe: one atomic store

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Lines on stderr must not land in the middle of a live status line on a terminal.
void ClearStatusLine() {
  if (::isatty(STDERR_FILENO)) std::fputs("\r\033[K", stderr);
}

// Follows a child's log file as the child writes it; hands out complete lines only.
class LogFollower {
 public:
  explicit LogFollower(std::string path) : path_(std::move(path)) {}

  std::vector<std::string> NewLines() {
    std::ifstream in(path_, std::ios::binary);
    if (in) {
      in.seekg(offset_);
      std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      offset_ += static_cast<std::streamoff>(chunk.size());
      partial_ += chunk;
    }
    std::vector<std::string> lines;
    size_t begin = 0;
    for (size_t nl = partial_.find('\n'); nl != std::string::npos; nl = partial_.find('\n', begin)) {
      lines.push_back(partial_.substr(begin, nl - begin));
      begin = nl + 1;
    }
    partial_.erase(0, begin);
    return lines;
  }

  // At the child's end: what is left, the last line even without its newline.
  std::vector<std::string> Rest() {
    std::vector<std::string> lines = NewLines();
    if (!partial_.empty()) lines.push_back(std::exchange(partial_, {}));
    return lines;
  }

 private:
  std::string path_;
  std::streamoff offset_ = 0;
  std::string partial_;
};

enum class SeedState { kWaiting, kRunning, kTrained, kFailed, kStopped };

struct Slot {
  const SeedRun* run = nullptr;
  std::string log_path;
  ChildProcess proc;
  std::unique_ptr<LogFollower> log;
  SeedState state = SeedState::kWaiting;
  Clock::time_point start;
  std::string progress;  // "ep 12/40" of its last progress line
};

// "ep 12/40" out of a progress line of either mode ("ep 12/40 | ..." in process,
// "<run id>: ep 12/40 | ..." distributed); "" when the line has none.
std::string EpisodeProgress(const std::string& line) {
  for (size_t p = line.find("ep "); p != std::string::npos; p = line.find("ep ", p + 1)) {
    if (p > 0 && line[p - 1] != ' ') continue;
    const size_t digits = p + 3;
    if (digits >= line.size() || line[digits] < '0' || line[digits] > '9') continue;
    return line.substr(p, line.find(' ', digits) - p);
  }
  return "";
}

bool IsWarningOrError(const std::string& line) {
  return line.find("] [warning] ") != std::string::npos ||
         line.find("] [error] ") != std::string::npos ||
         line.find("] [critical] ") != std::string::npos || line.rfind("cemrrl ", 0) == 0;
}

std::string StatusText(const std::vector<Slot>& slots) {
  std::string s = "seeds:";
  for (const Slot& slot : slots) {
    s += &slot == &slots.front() ? " " : " | ";
    s += std::to_string(slot.run->seed);
    s += ' ';
    switch (slot.state) {
      case SeedState::kWaiting: s += "waiting"; break;
      case SeedState::kRunning: s += slot.progress.empty() ? "starting" : slot.progress; break;
      case SeedState::kTrained: s += "done"; break;
      case SeedState::kStopped: s += "stopped"; break;
      default: s += "failed"; break;
    }
  }
  return s;
}

// Relays a running child's new log lines: every line prefixed with its seed when the seeds
// run one at a time; side by side only warnings and errors (the rest stays in its
// train.log), the progress feeding the status line.
void Relay(Slot& slot, const std::vector<std::string>& lines, bool side_by_side) {
  for (const std::string& line : lines) {
    if (std::string ep = EpisodeProgress(line); !ep.empty()) slot.progress = std::move(ep);
    if (side_by_side && !IsWarningOrError(line)) continue;
    ClearStatusLine();
    std::fprintf(stderr, "[seed %llu] %s\n", static_cast<unsigned long long>(slot.run->seed),
                 line.c_str());
  }
  std::fflush(stderr);
}

void Start(Slot& slot) {
  slot.start = Clock::now();
  // Made only now: a seed a signal keeps from starting leaves no empty folder behind.
  Status made = EnsureWritableDir(slot.run->dir);
  Result<ChildProcess> child =
      made.ok() ? ChildProcess::Spawn(slot.run->argv, {}, slot.log_path) : Result<ChildProcess>(made);
  if (!child.ok()) {
    slot.state = SeedState::kFailed;
    ClearStatusLine();
    spdlog::error("seed {}: not started: {}", slot.run->seed, child.status().message());
    return;
  }
  slot.proc = std::move(child).value();
  slot.log = std::make_unique<LogFollower>(slot.log_path);
  slot.state = SeedState::kRunning;
  ClearStatusLine();
  spdlog::info("seed {}: training in {} (log {})", slot.run->seed, slot.run->dir, slot.log_path);
}

void Finish(Slot& slot, const ExitInfo& exit, bool side_by_side) {
  Relay(slot, slot.log->Rest(), side_by_side);
  const std::string took = FormatDuration(SecondsSince(slot.start));
  ClearStatusLine();
  if (exit.clean()) {
    // A signal asked the child to stop: it checkpointed and exited 0, but did not finish.
    slot.state = g_stop.load() ? SeedState::kStopped : SeedState::kTrained;
    spdlog::info("seed {}: {} after {} ({})", slot.run->seed,
                 slot.state == SeedState::kTrained ? "trained" : "stopped", took, slot.run->dir);
    return;
  }
  slot.state = SeedState::kFailed;
  spdlog::error("seed {}: {} after {}", slot.run->seed, exit.ToString(), took);
  if (side_by_side) {  // its lines were not shown: the end of its log says why
    const std::string tail = TailOfFile(slot.log_path, 8);
    if (!tail.empty()) std::fprintf(stderr, "%s%s", tail.c_str(), tail.back() == '\n' ? "" : "\n");
  }
}

// Starts children up to plan.parallel at a time until every seed ran or a signal asks to
// stop (forwarded to the running children). A failed seed does not stop the others: the
// flags were checked before any started, so a failure is that run's own.
void RunAll(const SeedsPlan& plan, std::vector<Slot>& slots) {
  const bool side_by_side = plan.parallel > 1;
  ProgressLine status;
  bool forwarded = false;
  size_t next = 0;
  while (true) {
    size_t running = 0;
    for (const Slot& s : slots) running += s.state == SeedState::kRunning;
    while (!g_stop.load() && next < slots.size() &&
           running < static_cast<size_t>(plan.parallel)) {
      Start(slots[next++]);
      running += slots[next - 1].state == SeedState::kRunning;
    }
    if (running == 0) break;
    if (g_stop.load() && !forwarded) {
      forwarded = true;
      ClearStatusLine();
      spdlog::info("stop requested: the running seeds checkpoint and stop");
      for (Slot& s : slots) {
        if (s.state == SeedState::kRunning) s.proc.Signal(SIGINT);
      }
    }
    for (Slot& s : slots) {
      if (s.state != SeedState::kRunning) continue;
      Relay(s, s.log->NewLines(), side_by_side);
      if (std::optional<ExitInfo> exit = s.proc.Poll()) Finish(s, *exit, side_by_side);
    }
    if (side_by_side) status.Update(StatusText(slots));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (side_by_side) {
    status.Update(StatusText(slots), true);
    status.Finish();
  }
}

std::string SeedList(const std::vector<const Slot*>& slots) {
  std::string s;
  for (const Slot* slot : slots) s += (s.empty() ? "" : ", ") + std::to_string(slot->run->seed);
  return s;
}

// The table `cemrrl eval --runs` prints for the trained seeds, on config.eval's episodes
// (the ones each run's own table would have played): rows over seeds, then per seed. Each
// run folder also gets its own eval.md / eval.csv, as a single run's would.
int TableOverSeeds(const SeedsPlan& plan, const std::vector<const Slot*>& trained) {
  const EvalSpec spec = FinalEvalSpec(plan.config, plan.eval_episodes);
  Result<std::vector<sim::WorldModel>> models = FinalEvalModels(plan.config, spec);
  if (!models.ok()) return ReportError("train", models.status());
  std::vector<sim::EvalRow> all, labelled;
  struct SeedRows {
    const Slot* slot;
    std::string policy;  // the checkpoint played
    std::vector<sim::EvalRow> rows;
  };
  std::vector<SeedRows> per_seed;
  for (const Slot* slot : trained) {
    const std::string seed = "seed " + std::to_string(slot->run->seed);
    Result<std::string> policy = RunFolderPolicy(slot->run->dir);
    Result<EvalMethod> method = policy.ok() ? CheckpointMethod(*policy)
                                            : Result<EvalMethod>(policy.status());
    if (!method.ok()) return ReportError("train", InvalidArgument(seed + ": " + method.status().message()));
    const std::string name = method->name;
    method->name += " " + seed;  // the progress line says which seed plays
    std::vector<EvalMethod> one{std::move(*method)};
    Result<std::vector<sim::EvalRow>> rows =
        PlayMethods(spec, *models, one, true, /*skip_unplayable=*/true);
    if (!rows.ok()) return ReportError("train", InvalidArgument(seed + ": " + rows.status().message()));
    std::vector<sim::EvalRow> own = *rows;
    for (sim::EvalRow& r : own) r.method = name;
    for (sim::EvalRow r : own) {
      all.push_back(r);
      r.method += " [" + seed + "]";
      labelled.push_back(std::move(r));
    }
    per_seed.push_back({slot, *policy, std::move(own)});
  }
  // After the trained policies, as the table lists them.
  std::vector<EvalMethod> references = ReferenceMethods(plan.config);
  Result<std::vector<sim::EvalRow>> reference_rows =
      PlayMethods(spec, *models, references, true, /*skip_unplayable=*/true);
  if (!reference_rows.ok()) return ReportError("train", reference_rows.status());
  for (auto& [slot, policy, own] : per_seed) {
    own.insert(own.end(), reference_rows->begin(), reference_rows->end());
    SortByPedestrians(&own);
    const std::string table = sim::MarkdownTable(own) + "\n" + EvalLegend(false);
    Status st = WriteTextFile(slot->run->dir + "/eval.md",
                              "<!-- checkpoint " + policy + " (train --seeds) -->\n\n" + table);
    if (st.ok()) st = WriteTextFile(slot->run->dir + "/eval.csv", sim::CsvTable(own));
    if (!st.ok()) return ReportError("train", st);
  }
  all.insert(all.end(), reference_rows->begin(), reference_rows->end());
  SortByPedestrians(&all);
  SortByPedestrians(&labelled);
  const std::vector<sim::EvalRow> over_seeds = MeanOverSeeds(all);
  const std::string table = sim::MarkdownTable(over_seeds) + "\n" +
                            EvalLegend(over_seeds.size() < all.size()) + "\nPer seed:\n\n" +
                            sim::MarkdownTable(labelled);
  std::fprintf(stdout, "\nEvaluation over %zu seed%s (%d episodes per pedestrian count):\n\n%s",
               trained.size(), trained.size() == 1 ? "" : "s", plan.eval_episodes, table.c_str());
  std::fflush(stdout);
  Status st = WriteTextFile(plan.table_prefix + ".md", "<!-- " + CommandLine() + " -->\n\n" + table);
  if (st.ok()) st = WriteTextFile(plan.table_prefix + ".csv", sim::CsvTable(over_seeds));
  if (!st.ok()) return ReportError("train", st);
  spdlog::info("table over seeds: {}.md, {}.csv", plan.table_prefix, plan.table_prefix);
  return 0;
}

}  // namespace

Result<std::vector<uint64_t>> ParseSeedList(std::string_view text) {
  std::vector<uint64_t> seeds;
  std::set<uint64_t> seen;
  if (Trim(text).empty()) return InvalidArgument("--seeds: empty list (e.g. --seeds 1,2,3)");
  while (true) {
    const size_t comma = text.find(',');
    const std::string_view entry = Trim(text.substr(0, comma));
    uint64_t seed = 0;
    const auto [end, ec] = std::from_chars(entry.data(), entry.data() + entry.size(), seed);
    if (entry.empty() || ec != std::errc() || end != entry.data() + entry.size() || seed == 0) {
      return InvalidArgument("--seeds '" + std::string(entry) +
                             "': every seed must be a positive integer (e.g. --seeds 1,2,3)");
    }
    if (seed >= kFirstHeldOutSeed) {
      return InvalidArgument("--seeds " + std::string(entry) +
                             ": training seeds stay below 1000000000 (validation and test "
                             "episodes use the seeds above)");
    }
    if (!seen.insert(seed).second) {
      return InvalidArgument("--seeds: seed " + std::to_string(seed) + " is given twice");
    }
    seeds.push_back(seed);
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  return seeds;
}

std::string SeedRunFolder(const std::string& base, uint64_t seed) {
  return base + "-s" + std::to_string(seed);
}

int RunSeeds(const SeedsPlan& plan) {
  std::vector<Slot> slots(plan.runs.size());
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    slots[i].run = &plan.runs[i];
    slots[i].log_path = plan.runs[i].dir + "/train.log";
  }
  spdlog::info("{} seeds, {} at a time", plan.runs.size(), plan.parallel);
  g_stop.store(false);
  std::signal(SIGINT, OnSeedsStopSignal);
  std::signal(SIGTERM, OnSeedsStopSignal);
  RunAll(plan, slots);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  std::vector<const Slot*> trained, failed, stopped, not_started;
  for (const Slot& s : slots) {
    switch (s.state) {
      case SeedState::kTrained: trained.push_back(&s); break;
      case SeedState::kFailed: failed.push_back(&s); break;
      case SeedState::kStopped: stopped.push_back(&s); break;
      default: not_started.push_back(&s); break;
    }
  }
  if (g_stop.load()) {
    std::string what = "stopped by a signal, no table";
    if (!stopped.empty()) {
      what += "; seeds stopped early: " + SeedList(stopped) + " (each continues with train "
              "--resume <its folder>)";
    }
    if (!not_started.empty()) what += "; not started: " + SeedList(not_started);
    if (!failed.empty()) what += "; failed: " + SeedList(failed);
    return ReportError("train", Internal(what));
  }
  int rc = 0;
  if (plan.eval_episodes > 0 && !trained.empty()) rc = TableOverSeeds(plan, trained);
  // Last, under the table: the line a script or a reader looks for.
  if (!failed.empty()) {
    std::string logs;
    for (const Slot* s : failed) logs += (logs.empty() ? "" : ", ") + s->log_path;
    rc = ReportError("train", Internal("seeds failed: " + SeedList(failed) + " (see " + logs +
                                       ")" +
                                       (plan.eval_episodes > 0 && !trained.empty()
                                            ? "; the table covers the others" : "")));
  }
  return rc;
}

}  // namespace cemrrl::run
