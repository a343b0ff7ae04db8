// Replay costs at the paper's sizes (docs/behaviour.md §5.1): 2e5 transitions, batch 256. Run:
//   build/bin/replay_bench  (or build-*/replay/replay_bench)
#include <benchmark/benchmark.h>

#include <vector>

#include "cemrrl/replay/transition_buffer.h"

namespace {

constexpr size_t kCapacity = 200000;
constexpr size_t kDim = 128;  // a plausible record width (floats)
constexpr size_t kBatch = 256;

// A full ring of episodes of 20..84 steps (the paper's 21 s limit is 84 steps).
cemrrl::replay::TransitionBuffer& FullBuffer() {
  static cemrrl::replay::TransitionBuffer buf = [] {
    cemrrl::replay::TransitionBuffer b(kCapacity, kDim);
    std::vector<float> rec(84 * kDim, 0.5f);
    for (uint64_t ep = 0; b.total_inserted() < kCapacity + 1000; ++ep) {
      const size_t len = 20 + ep % 65;
      b.InsertEpisode(ep, std::span<const float>(rec.data(), len * kDim));
    }
    return b;
  }();
  return buf;
}

void BM_SampleTransitions(benchmark::State& state) {
  cemrrl::replay::TransitionBuffer& buf = FullBuffer();
  cemrrl::Rng rng(1);
  std::vector<size_t> idx(kBatch);
  for (auto _ : state) {
    buf.SampleTransitions(kBatch, rng, idx);
    benchmark::DoNotOptimize(idx.data());
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_SampleTransitions);

void BM_SampleTrajectoryUniform(benchmark::State& state) {
  cemrrl::replay::TransitionBuffer& buf = FullBuffer();
  cemrrl::Rng rng(1);
  std::vector<size_t> idx(kBatch);
  for (auto _ : state) {
    buf.SampleTrajectoryUniform(kBatch, rng, idx);
    benchmark::DoNotOptimize(idx.data());
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_SampleTrajectoryUniform);

// Sample indices and gather the records into a batch matrix, as a learner does.
void BM_SampleAndGather(benchmark::State& state) {
  cemrrl::replay::TransitionBuffer& buf = FullBuffer();
  cemrrl::Rng rng(1);
  std::vector<size_t> idx(kBatch);
  std::vector<float> batch(kBatch * kDim);
  for (auto _ : state) {
    buf.SampleTrajectoryUniform(kBatch, rng, idx);
    for (size_t k = 0; k < kBatch; ++k) {
      const std::span<const float> r = buf.record(idx[k]);
      std::copy(r.begin(), r.end(), batch.begin() + k * kDim);
    }
    benchmark::DoNotOptimize(batch.data());
  }
  state.SetBytesProcessed(state.iterations() * kBatch * kDim * sizeof(float));
}
BENCHMARK(BM_SampleAndGather);

// Steady-state step insert into a full ring (evictions included), one episode = 84 steps.
void BM_InsertStep(benchmark::State& state) {
  cemrrl::replay::TransitionBuffer& buf = FullBuffer();
  std::vector<float> rec(kDim, 0.25f);
  static uint64_t ep = uint64_t{1} << 40;  // the shared ring outlives one run
  static uint32_t t = 0;
  for (auto _ : state) {
    buf.Insert(ep, t, rec);
    if (++t == 84) {
      buf.EndEpisode(ep++);
      t = 0;
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_InsertStep);

}  // namespace

BENCHMARK_MAIN();
