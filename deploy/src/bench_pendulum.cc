// `cemrrl bench pendulum`: the SAC core's correctness anchor. Trains MultiRobotSac on three
// independent Pendulum-v1 swing-ups per seed and reports, per seed, the deterministic return
// at the budget and the first step at which it reached the bars (>= -200 within 20k steps,
// the stretch >= -160 within 10k), with a CSV of every evaluation for the curve.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "bench_suites.h"
#include "cemrrl/learner/pendulum_anchor.h"
#include "cemrrl/run/util.h"

namespace cemrrl::deploy {

using run::ParseIntList;
using run::ReportError;
namespace {

struct PendulumBenchOptions {
  std::string seeds = "1,2,3";
  int64_t steps = 20000;
  int64_t eval_every = 1000;
  std::string csv;
};

std::string FirstReach(const std::vector<learner::PendulumEval>& evals, double bar, int64_t within) {
  for (const learner::PendulumEval& e : evals) {
    if (e.step > within) break;
    if (e.step > 0 && e.mean_return >= bar) return std::to_string(e.step);
  }
  return "not within " + std::to_string(within);
}

int Run(const PendulumBenchOptions& o) {
  Result<std::vector<int>> seeds = ParseIntList(o.seeds, "--seeds");
  if (!seeds.ok()) return ReportError("bench pendulum", seeds.status());
  if (o.steps <= 0 || o.eval_every <= 0) {
    return ReportError("bench pendulum", InvalidArgument("--steps and --eval-every must be > 0"));
  }
  std::FILE* csv = nullptr;
  if (!o.csv.empty()) {
    csv = std::fopen(o.csv.c_str(), "w");
    if (csv == nullptr) {
      return ReportError("bench pendulum", InvalidArgument("cannot write --csv '" + o.csv + "'"));
    }
    std::fprintf(csv, "seed,step,mean_return,min_return,max_return,seconds\n");
  }
  std::string table =
      "| seed | return at the budget | best return | first >= -200 (step) | first >= -160 (step) | "
      "wall s |\n|---|---|---|---|---|---|\n";
  bool all_pass = true;
  for (int seed : *seeds) {
    learner::PendulumAnchorOptions po;
    po.seed = static_cast<uint64_t>(seed);
    po.steps = o.steps;
    po.eval_every = o.eval_every;
    const auto evals = learner::RunPendulumAnchor(po, [&](const learner::PendulumEval& e) {
      spdlog::info("pendulum seed {}: step {}/{} | return {:.1f} (min {:.1f}, max {:.1f}) | {:.0f} "
                   "steps/s",
                   seed, e.step, o.steps, e.mean_return, e.min_return, e.max_return,
                   e.seconds > 0 ? e.step / e.seconds : 0.0);
      if (csv != nullptr) {
        std::fprintf(csv, "%d,%lld,%.3f,%.3f,%.3f,%.2f\n", seed, static_cast<long long>(e.step),
                     e.mean_return, e.min_return, e.max_return, e.seconds);
        std::fflush(csv);
      }
    });
    double best = -1e300;
    for (const auto& e : evals) best = std::max(best, e.mean_return);
    const std::string at200 = FirstReach(evals, -200.0, 20000);
    all_pass = all_pass && at200.find("not") == std::string::npos;
    char row[256];
    std::snprintf(row, sizeof(row), "| %d | %.1f | %.1f | %s | %s | %.0f |\n", seed,
                  evals.back().mean_return, best, at200.c_str(),
                  FirstReach(evals, -160.0, 10000).c_str(), evals.back().seconds);
    table += row;
  }
  if (csv != nullptr && std::fclose(csv) != 0) {
    return ReportError("bench pendulum", InvalidArgument("writing --csv '" + o.csv + "' failed"));
  }
  std::printf("`cemrrl bench pendulum --seeds %s --steps %lld` on %s; deterministic return per "
              "pendulum episode (200 steps), mean of 10 episodes x 3 pendulums\n\n%s",
              o.seeds.c_str(), static_cast<long long>(o.steps), MachineDescription().c_str(),
              table.c_str());
  return all_pass ? 0 : 1;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<PendulumBenchOptions>();
  sub->add_option("--seeds", o->seeds, "Comma-separated seeds")->capture_default_str();
  sub->add_option("--steps", o->steps, "Env steps per seed")->capture_default_str();
  sub->add_option("--eval-every", o->eval_every, "Steps between evaluations")->capture_default_str();
  sub->add_option("--csv", o->csv, "Write every evaluation here (seed, step, return, ...)");
  return [o] { return Run(*o); };
}

const BenchSuiteRegistrar kSuite{
    "pendulum", "SAC core anchor: Pendulum-v1 swing-up, return per seed (exit 1 below -200)", &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
