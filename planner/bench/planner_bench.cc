// Cost of one planning step (docs/benchmarks.md, "Planner"): the oracle's forecast and CEM
// over the team's action sequences, at the default settings and at 5 and 9 pedestrians.
#include <benchmark/benchmark.h>

#include <string>

#include "cemrrl/planner/planner_policy.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::planner {
namespace {

void BM_OracleStep(benchmark::State& state) {
  const int humans = static_cast<int>(state.range(0));
  Result<sim::WorldModel> model =
      sim::MakeScenario("circle_crossing(humans=" + std::to_string(humans) + ",profile=paper)");
  if (!model.ok()) {
    state.SkipWithError(model.status().message().c_str());
    return;
  }
  sim::Env env(*model, 1000000000ULL + humans * 1000000ULL);
  OraclePolicy oracle(*model, PlannerParams{});
  for (auto _ : state) {
    if (env.done()) env.Reset();
    benchmark::DoNotOptimize(env.Step(oracle.Act(env)));
  }
}
BENCHMARK(BM_OracleStep)->Arg(5)->Arg(9)->Unit(benchmark::kMillisecond);

void BM_PerceivedPlannerStep(benchmark::State& state) {
  Result<sim::WorldModel> model = sim::MakeScenario("circle_crossing(humans=5,profile=paper)");
  if (!model.ok()) {
    state.SkipWithError(model.status().message().c_str());
    return;
  }
  sim::Env env(*model, 1000000000ULL + 5000000ULL);
  const CrowdModel crowd = state.range(0) == 0 ? CrowdModel::kConstantVelocity : CrowdModel::kOrca;
  PerceivedPlannerPolicy planner(*model, PlannerParams{}, crowd, sim::TrackerSettings{});
  for (auto _ : state) {
    if (env.done()) env.Reset();
    benchmark::DoNotOptimize(env.Step(planner.Act(env)));
  }
}
BENCHMARK(BM_PerceivedPlannerStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cemrrl::planner

BENCHMARK_MAIN();
