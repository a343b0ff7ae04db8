// Simulator throughput (single thread): env steps/s with random actions for 5, 7, 9
// pedestrians (target ≥ 100k/s at 5: ORCA for every pedestrian every step, 3 robots), the
// bare world step, and the cost of building the observations the learners read.
//   ./sim_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "cemrrl/sim/env.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::sim {
namespace {

constexpr int kActionPool = 4096;  // pre-drawn so the RNG of the actions is not measured

std::vector<JointAction> RandomActions() {
  Rng rng(17);
  std::vector<JointAction> pool(kActionPool);
  for (JointAction& a : pool) {
    for (double& x : a) x = rng.Uniform(-1.0, 1.0);
  }
  return pool;
}

WorldModel Model(int humans) {
  return *MakeScenario("circle_crossing(humans=" + std::to_string(humans) + ")");
}

// Env::Step = world step + three perceptions + metrics (resets amortised in).
void BM_EnvStep(benchmark::State& state) {
  Env env(Model(static_cast<int>(state.range(0))), 1);
  const std::vector<JointAction> actions = RandomActions();
  size_t k = 0;
  for (auto _ : state) {
    if (env.done()) env.Reset();
    benchmark::DoNotOptimize(env.Step(actions[k++ % kActionPool]));
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EnvStep)->Arg(5)->Arg(7)->Arg(9);

// StepWorld alone (ORCA + robots + sweep + rewards), no perception.
void BM_WorldStep(benchmark::State& state) {
  const WorldModel model = Model(static_cast<int>(state.range(0)));
  Rng rng(1);
  OrcaSolver orca(model.orca);
  WorldState ws;
  ResetWorld(model, rng, &ws);
  const std::vector<JointAction> actions = RandomActions();
  size_t k = 0;
  for (auto _ : state) {
    if (ws.outcome != Outcome::kRunning) ResetWorld(model, rng, &ws);
    benchmark::DoNotOptimize(StepWorld(model, actions[k++ % kActionPool], rng, &orca, &ws));
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldStep)->Arg(5)->Arg(7)->Arg(9);

// Views the learners read each step: the MLP view of 3 robots + the joint view.
void BM_Observations(benchmark::State& state) {
  Env env(Model(static_cast<int>(state.range(0))), 1);
  std::vector<float> mlp(env.mlp_obs_dim()), joint(kJointDim);
  for (auto _ : state) {
    for (int i = 0; i < kNumRobots; ++i) env.MlpObs(i, mlp);
    env.JointObs(joint);
    benchmark::DoNotOptimize(mlp.data());
    benchmark::DoNotOptimize(joint.data());
  }
}
BENCHMARK(BM_Observations)->Arg(5)->Arg(9);

// Attention views of 3 robots (all rows).
void BM_AttentionObs(benchmark::State& state) {
  Env env(Model(static_cast<int>(state.range(0))), 1);
  std::vector<float> att(env.attention_obs_dim());
  for (auto _ : state) {
    for (int i = 0; i < kNumRobots; ++i) env.AttentionObs(i, att);
    benchmark::DoNotOptimize(att.data());
  }
}
BENCHMARK(BM_AttentionObs)->Arg(5)->Arg(9);

}  // namespace
}  // namespace cemrrl::sim

BENCHMARK_MAIN();
