// Attention encoder (docs/behaviour.md §5.7) in float: batch-1 forward latency (the rollout hot path,
// 2 robots + 5/7/9 pedestrians) and batch-256 forward+backward (one learner update).
// GFLOP/s counts 2 flops per multiply-add of the GEMMs and attention products; backward is
// counted as 2× forward (dW and dx per projection, four R×R products per head).
// BM_GemmBaseline runs the encoder's projection GEMMs (embed, QKV, out-proj, FFN1, FFN2;
// forward, dW and dx) as plain Eigen products on preallocated matrices: the machine's
// ceiling for these shapes. Run both in one process and compare GFLOP/s.
#include <benchmark/benchmark.h>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/attention.h"

namespace cemrrl::nn {
namespace {

using MatF = Matrix<float>;

MatF Random(Rng* rng, int rows, int cols) {
  MatF m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng->Normal());
  return m;
}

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
    x = Random(&rng, 10, batch * rows);
  }
};

void SetFlops(benchmark::State& state, double flops) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Forward(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const int rows = static_cast<int>(state.range(1));
  Fixture f(batch, rows);
  for (auto _ : state) {
    f.encoder.Forward(f.params, f.x, rows, &f.y, &f.cache);
    benchmark::DoNotOptimize(f.y.data());
  }
  SetFlops(state, f.encoder.ForwardFlops(batch, rows));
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
  SetFlops(state, 3.0 * f.encoder.ForwardFlops(batch, rows));
}

// One projection y = W x of the encoder with its backward operands, all preallocated.
struct GemmLayer {
  MatF w, dw, x, y, dy, dx;
  GemmLayer(Rng* rng, int in, int out, int n)
      : w(Random(rng, out, in)), dw(MatF::Zero(out, in)), x(Random(rng, in, n)),
        y(out, n), dy(Random(rng, out, n)), dx(in, n) {}
  double ForwardFlops() const { return 2.0 * w.size() * x.cols(); }
};

// Args: batch, rows, with_backward (0: the forward products only, against BM_Forward).
void BM_GemmBaseline(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0) * state.range(1));
  const bool with_backward = state.range(2) != 0;
  const AttentionShape s;
  const int d = s.model_dim, f = s.ffn_dim;
  Rng rng(2);
  // Same shapes as the encoder: embed, QKV, out-proj, FFN1, FFN2.
  std::vector<GemmLayer> layers;
  layers.emplace_back(&rng, s.in_dim, d, n);
  layers.emplace_back(&rng, d, 3 * d, n);
  layers.emplace_back(&rng, d, d, n);
  layers.emplace_back(&rng, d, f, n);
  layers.emplace_back(&rng, f, d, n);
  double flops = 0;
  for (const GemmLayer& l : layers) flops += (with_backward ? 3.0 : 1.0) * l.ForwardFlops();
  for (auto _ : state) {
    for (GemmLayer& l : layers) l.y.noalias() = l.w * l.x;
    if (!with_backward) continue;
    for (auto it = layers.rbegin(); it != layers.rend(); ++it) {
      it->dw.noalias() += it->dy * it->x.transpose();
      it->dx.noalias() = it->w.transpose() * it->dy;
    }
    benchmark::ClobberMemory();
  }
  SetFlops(state, flops);
}

// Batch 768 = the critic's one encoder over 3 robots' observations of a 256-batch.
BENCHMARK(BM_Forward)->Args({1, 7})->Args({1, 9})->Args({1, 11})->Args({256, 7})->Args({768, 7});
BENCHMARK(BM_ForwardBackward)->Args({256, 7})->Args({256, 11})->Args({768, 7});
BENCHMARK(BM_GemmBaseline)
    ->Args({256, 7, 0})
    ->Args({768, 7, 0})
    ->Args({256, 7, 1})
    ->Args({256, 11, 1})
    ->Args({768, 7, 1});

}  // namespace
}  // namespace cemrrl::nn

BENCHMARK_MAIN();
