// Attention encoder (docs/behaviour.md §5.7) in float: batch-1 forward latency (the rollout hot path,
// 2 robots + 5/7/9 pedestrians) and batch-256 forward+backward (one learner update).
// GFLOP/s counts 2 flops per multiply-add of the GEMMs and attention products; backward is
// counted as 2× forward (dW and dx per projection, four R×R products per head).
#include <benchmark/benchmark.h>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/attention.h"

namespace cemrrl::nn {
namespace {

struct Fixture {
  ParamLayout layout;
  AttentionEncoder<float> encoder;
  ParamBuffer<float> params;
  Matrix<float> x;
  AttentionCache<float> cache;
  Matrix<float> y;

  Fixture(int batch, int rows) {
    encoder = AttentionEncoder<float>(&layout, "enc", AttentionShape{});
    params = ParamBuffer<float>(layout);
    Rng rng(1);
    encoder.Init(&params, &rng);
    x.resize(10, batch * rows);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
  }
};

void BM_Forward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const int rows = static_cast<int>(state.range(1));
  Fixture f(batch, rows);
  for (auto _ : state) {
    f.encoder.Forward(f.params, f.x, rows, &f.y, &f.cache);
    benchmark::DoNotOptimize(f.y.data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(f.encoder.ForwardFlops(batch, rows) * 1e-9,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ForwardBackward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const int rows = static_cast<int>(state.range(1));
  Fixture f(batch, rows);
  Matrix<float> dy = Matrix<float>::Ones(64, batch);
  Matrix<float> dx;
  for (auto _ : state) {
    f.encoder.Forward(f.params, f.x, rows, &f.y, &f.cache);
    f.encoder.Backward(&f.params, &f.cache, dy, &dx);
    benchmark::DoNotOptimize(f.params.grads().data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(
      3.0 * f.encoder.ForwardFlops(batch, rows) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_Forward)->Args({1, 7})->Args({1, 9})->Args({1, 11})->Args({256, 7});
BENCHMARK(BM_ForwardBackward)->Args({256, 7})->Args({256, 11});

}  // namespace
}  // namespace cemrrl::nn

BENCHMARK_MAIN();
