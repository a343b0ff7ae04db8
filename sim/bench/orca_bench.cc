// ORCA hot path: OrcaSolver::ComputeVelocities for N agents of a circle-crossing crowd
// (pedestrians of docs/behaviour.md §1: radius 0.3, speed 1, circle 5 m, jitter ±0.5),
// advanced between calls so the solver sees a realistic mix of free, constrained and
// infeasible programs.
// Reports ns per ComputeVelocities call and per agent velocity.
#include <benchmark/benchmark.h>

#include <numbers>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/sim/orca.h"

namespace cemrrl::sim {
namespace {

struct Crowd {
  std::vector<OrcaAgent> agents;
  std::vector<Vec2> goals;
};

Crowd MakeCrowd(int n, uint64_t seed) {
  Rng rng(seed);
  Crowd c;
  for (int i = 0; i < n; ++i) {
    const Vec2 p = Rotate({5.0, 0.0}, 2.0 * std::numbers::pi * i / n);
    OrcaAgent a;
    a.position = p + Vec2{rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5)};
    c.agents.push_back(a);
    c.goals.push_back(-p);
  }
  return c;
}

// One simulation step: preferred velocities toward the goals, p += Δt·v.
void Advance(Crowd* c, std::span<const Vec2> v) {
  for (size_t i = 0; i < c->agents.size(); ++i) {
    OrcaAgent& a = c->agents[i];
    a.velocity = v[i];
    a.position += v[i] * 0.25;
    const Vec2 d = c->goals[i] - a.position;
    a.pref_velocity = AbsSq(d) <= 1.0 ? d : Normalized(d);
  }
}

void BM_ComputeVelocities(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  // Pre-record 64 steps of an episode so that the timed loop only runs the solver.
  constexpr int kSteps = 64;
  std::vector<Crowd> frames;
  {
    Crowd c = MakeCrowd(n, 42);
    OrcaSolver solver;
    std::vector<Vec2> v(c.agents.size());
    Advance(&c, v);
    for (int s = 0; s < kSteps; ++s) {
      frames.push_back(c);
      solver.ComputeVelocities(c.agents, v);
      Advance(&c, v);
    }
  }
  OrcaSolver solver;
  std::vector<Vec2> out(static_cast<size_t>(n));
  size_t k = 0;
  for (auto _ : state) {
    solver.ComputeVelocities(frames[k].agents, out);
    benchmark::DoNotOptimize(out.data());
    k = (k + 1) % frames.size();
  }
  state.counters["ns_per_agent"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * n,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["lp3_per_call"] =
      static_cast<double>(solver.lp3_fallbacks()) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ComputeVelocities)->Arg(5)->Arg(7)->Arg(9)->Arg(20);

}  // namespace
}  // namespace cemrrl::sim

BENCHMARK_MAIN();
