// cemrrl_nn benchmarks (float, one core). GFLOP/s counts 2 flops per multiply-add of the
// Linear layers: forward F, backward 2F (dW and dx), minus the first layer's dx when it is not
// needed. BM_Gemm* run the SAME products on plain Eigen matrices (the machine's ceiling for
// these shapes); the ratio ours / Gemm is the efficiency target (>= 50%).
//   (a) intrinsic update, batch 256: f^ (+ frozen f forward), h on o_t and o_t+1, g; Adam.
//   (b) one robot's MLP critic + actor update, batch 256.
//   (c) batch-1 actor forward latency.
#include <benchmark/benchmark.h>

#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/adam.h"
#include "cemrrl/nn/loss.h"
#include "cemrrl/nn/mlp.h"
#include "cemrrl/nn/squashed_gaussian.h"
#include "cemrrl/nn/twin_q.h"

namespace cemrrl::nn {
namespace {

using MatF = Matrix<float>;
constexpr int kBatch = 256;
constexpr int kJoint = 57;  // joint intrinsic input (docs/behaviour.md §4, our layout)
constexpr int kObs = 79;    // per-robot MLP observation

MatF Random(Rng* rng, int rows, int cols) {
  MatF m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng->Normal());
  return m;
}

// One network with its own buffer, optimizer and cache.
struct Net {
  ParamLayout layout;
  Mlp<float> mlp;
  ParamBuffer<float> p;
  Adam<float> adam;
  MlpCache<float> cache;
  Net(MlpConfig config, uint64_t seed) {
    mlp = Mlp<float>(&layout, "net", std::move(config));
    p = ParamBuffer<float>(layout);
    adam = Adam<float>(p.size());
    Rng rng(seed);
    mlp.InitDefault(&p, &rng);
  }
  // FLOPs of forward + backward at this batch, with/without the input gradient.
  double TrainFlops(int batch, bool input_grad) const {
    const double fwd = mlp.ForwardFlops(batch);
    const Linear<float>& first = mlp.linear(0);
    return 3 * fwd - (input_grad ? 0.0 : 2.0 * first.in() * first.out() * batch);
  }
};

MlpConfig Paper(std::vector<int> sizes) {
  return MlpConfig{std::move(sizes), Activation::kLeakyRelu, true};
}
MlpConfig Reference(std::vector<int> sizes) {
  return MlpConfig{std::move(sizes), Activation::kRelu, false};
}

// f^/f, h, g of one profile.
struct IntrinsicNets {
  Net f_hat, f_target, h, g;
  explicit IntrinsicNets(bool paper)
      : f_hat(paper ? Paper({kJoint, 128, 16}) : Reference({kJoint, 128, 128, 128, 128, 16}), 1),
        f_target(paper ? Paper({kJoint, 128, 16}) : Reference({kJoint, 128, 128, 128, 128, 16}), 2),
        h(paper ? Paper({kJoint, 128, 128, 128, 16}) : Reference({kJoint, 128, 128, 16}), 3),
        g(paper ? Paper({32, 128, 128, 128, 6}) : Reference({32, 128, 128, 6}), 4) {}
  double Flops() const {
    return f_target.mlp.ForwardFlops(kBatch) + f_hat.TrainFlops(kBatch, false) +
           h.TrainFlops(2 * kBatch, false) + g.TrainFlops(kBatch, true);
  }
};

struct IntrinsicBatch {
  MatF o, o_next_both, a;  // o [57, B]; [o_t | o_t+1] [57, 2B]; a [6, B]
  MatF d_out, d_g_in, d_h, g_in, target_copy;
  explicit IntrinsicBatch(Rng* rng)
      : o(Random(rng, kJoint, kBatch)), o_next_both(Random(rng, kJoint, 2 * kBatch)),
        a(Random(rng, 6, kBatch)) {}
};

// L_f = E||f^(o) - f(o)||, L_g = E||g(h(o_t) || h(o_t+1)) - a||^2, one Adam step each.
void IntrinsicUpdate(IntrinsicNets* n, IntrinsicBatch* b, float lr) {
  const MatF& f_out = n->f_target.mlp.Forward(n->f_target.p, b->o, &n->f_target.cache);
  const MatF& fh_out = n->f_hat.mlp.Forward(n->f_hat.p, b->o, &n->f_hat.cache);
  L2NormLoss<float>(fh_out, f_out, &b->d_out);
  n->f_hat.p.ZeroGrad();
  n->f_hat.mlp.Backward(&n->f_hat.p, &n->f_hat.cache, b->d_out, nullptr, GradMode::kParamsOnly);
  n->f_hat.adam.Step(&n->f_hat.p, lr);
  // h on o_t and o_t+1 as one batch of 2B; g input stacks the two halves: [16 + 16, B].
  const MatF& hh = n->h.mlp.Forward(n->h.p, b->o_next_both, &n->h.cache);
  b->g_in.resize(32, kBatch);
  b->g_in.topRows(16) = hh.leftCols(kBatch);
  b->g_in.bottomRows(16) = hh.rightCols(kBatch);
  const MatF& pred = n->g.mlp.Forward(n->g.p, b->g_in, &n->g.cache);
  SquaredErrorLoss<float>(pred, b->a, &b->d_out);
  n->g.p.ZeroGrad();
  n->h.p.ZeroGrad();
  n->g.mlp.Backward(&n->g.p, &n->g.cache, b->d_out, &b->d_g_in);
  b->d_h.resize(16, 2 * kBatch);
  b->d_h.leftCols(kBatch) = b->d_g_in.topRows(16);
  b->d_h.rightCols(kBatch) = b->d_g_in.bottomRows(16);
  n->h.mlp.Backward(&n->h.p, &n->h.cache, b->d_h, nullptr, GradMode::kParamsOnly);
  n->g.adam.Step(&n->g.p, lr);
  n->h.adam.Step(&n->h.p, lr);
}

void SetFlops(benchmark::State& state, double flops) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_IntrinsicUpdate(benchmark::State& state) {
  IntrinsicNets nets(state.range(0) == 1);
  Rng rng(5);
  IntrinsicBatch batch(&rng);
  for (auto _ : state) {
    IntrinsicUpdate(&nets, &batch, 1e-4f);
    benchmark::DoNotOptimize(nets.h.p.values().data());
  }
  SetFlops(state, nets.Flops());
}
BENCHMARK(BM_IntrinsicUpdate)->Arg(1)->ArgName("paper")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IntrinsicUpdate)->Arg(0)->ArgName("reference")->Unit(benchmark::kMicrosecond);

// One network alone: forward + loss gradient + backward (no dx) + Adam, batch 256.
// range(0) selects the net, range(1) = 1 for Linear -> LayerNorm -> LeakyReLU, 0 for ReLU.
const std::vector<int>& NetSizes(int64_t which) {
  static const std::vector<std::vector<int>> kSizes = {
      {kJoint, 128, 16}, {kJoint, 128, 128, 128, 16}, {32, 128, 128, 128, 6}};
  return kSizes.at(which);
}

void BM_MlpUpdate(benchmark::State& state) {
  const std::vector<int>& sizes = NetSizes(state.range(0));
  Net net(state.range(1) == 1 ? Paper(sizes) : Reference(sizes), 20);
  Rng rng(21);
  const MatF x = Random(&rng, sizes.front(), kBatch);
  const MatF dy = Random(&rng, sizes.back(), kBatch);
  for (auto _ : state) {
    net.mlp.Forward(net.p, x, &net.cache);
    net.p.ZeroGrad();
    net.mlp.Backward(&net.p, &net.cache, dy, nullptr, GradMode::kParamsOnly);
    net.adam.Step(&net.p, 1e-4);
    benchmark::DoNotOptimize(net.p.values().data());
  }
  SetFlops(state, net.TrainFlops(kBatch, false));
}
BENCHMARK(BM_MlpUpdate)->ArgsProduct({{0, 1, 2}, {1, 0}})->ArgNames({"net", "ln"})
    ->Unit(benchmark::kMicrosecond);

// ---- GEMM baseline: the Linear products of a forward + backward on plain matrices. ----

struct GemmLayer {
  MatF w, dw, x, y, dy, dx;
};

std::vector<GemmLayer> MakeGemm(const std::vector<int>& sizes, int batch, Rng* rng) {
  std::vector<GemmLayer> layers;
  for (size_t k = 0; k + 1 < sizes.size(); ++k) {
    GemmLayer l;
    l.w = Random(rng, sizes[k + 1], sizes[k]);
    l.dw = MatF::Zero(sizes[k + 1], sizes[k]);
    l.x = Random(rng, sizes[k], batch);
    l.y = MatF(sizes[k + 1], batch);
    l.dy = Random(rng, sizes[k + 1], batch);
    l.dx = MatF(sizes[k], batch);
    layers.push_back(std::move(l));
  }
  return layers;
}

double RunGemm(std::vector<GemmLayer>* layers, bool train, bool input_grad) {
  double flops = 0;
  for (size_t k = 0; k < layers->size(); ++k) {
    GemmLayer& l = (*layers)[k];
    const double mac = 2.0 * l.w.rows() * l.w.cols() * l.x.cols();
    l.y.noalias() = l.w * l.x;
    flops += mac;
    if (!train) continue;
    l.dw.noalias() += l.dy * l.x.transpose();
    flops += mac;
    if (k > 0 || input_grad) {
      l.dx.noalias() = l.w.transpose() * l.dy;
      flops += mac;
    }
  }
  return flops;
}

void BM_GemmIntrinsic(benchmark::State& state) {
  const bool paper = state.range(0) == 1;
  Rng rng(6);
  std::vector<GemmLayer> f = MakeGemm(paper ? std::vector<int>{kJoint, 128, 16}
                                            : std::vector<int>{kJoint, 128, 128, 128, 128, 16},
                                      kBatch, &rng);
  std::vector<GemmLayer> ft = f;
  std::vector<GemmLayer> h = MakeGemm(paper ? std::vector<int>{kJoint, 128, 128, 128, 16}
                                            : std::vector<int>{kJoint, 128, 128, 16},
                                      2 * kBatch, &rng);
  std::vector<GemmLayer> g = MakeGemm(
      paper ? std::vector<int>{32, 128, 128, 128, 6} : std::vector<int>{32, 128, 128, 6}, kBatch,
      &rng);
  double flops = 0;
  for (auto _ : state) {
    flops = RunGemm(&ft, false, false) + RunGemm(&f, true, false) + RunGemm(&h, true, false) +
            RunGemm(&g, true, true);
    benchmark::DoNotOptimize(g.back().y.data());
  }
  SetFlops(state, flops);
}
BENCHMARK(BM_GemmIntrinsic)->Arg(1)->ArgName("paper")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GemmIntrinsic)->Arg(0)->ArgName("reference")->Unit(benchmark::kMicrosecond);

// ---- (b) one robot's MLP critic + actor update (SAC building blocks). ----

struct AcNets {
  Net actor{MlpConfig{{kObs, 256, 256, 4}, Activation::kRelu, false}, 7};
  Net critic{TwinQConfig(3 * kObs + 6), 8};
  Net critic_target{TwinQConfig(3 * kObs + 6), 9};
  // Critic update: actor fwd on o' (own robot), target critic fwd, critic fwd+bwd (no dx).
  // Actor update: actor fwd+bwd (no dx), critic fwd, critic bwd input-only (dx products).
  double Flops() const {
    const double cf = critic.mlp.ForwardFlops(kBatch);
    const double af = actor.mlp.ForwardFlops(kBatch);
    const double critic_update = af + cf + critic.TrainFlops(kBatch, false);
    const double actor_update = actor.TrainFlops(kBatch, false) + 2 * cf;
    return critic_update + actor_update;
  }
};

struct AcBatch {
  MatF obs, next_obs, critic_in, next_critic_in, eps;
  MatF d_q, d_in, d_action, d_trunk;
  RowVector<float> y, min_q, d_min, d_logp;
  SquashedGaussianCache<float> pi;
  explicit AcBatch(Rng* rng)
      : obs(Random(rng, kObs, kBatch)), next_obs(Random(rng, kObs, kBatch)),
        critic_in(Random(rng, 3 * kObs + 6, kBatch)),
        next_critic_in(Random(rng, 3 * kObs + 6, kBatch)), eps(Random(rng, 2, kBatch)),
        y(RowVector<float>::Zero(kBatch)) {}
};

void AcUpdate(AcNets* n, AcBatch* b, float lr) {
  // Critic target: a' ~ pi(o'), y = r + gamma (min Q'(o', a') - alpha log pi(a')).
  const MatF& next_trunk = n->actor.mlp.Forward(n->actor.p, b->next_obs, &n->actor.cache);
  SquashedGaussianSample<float>(next_trunk, b->eps, &b->pi);
  b->next_critic_in.bottomRows(2) = b->pi.action;
  const MatF& q_next =
      n->critic_target.mlp.Forward(n->critic_target.p, b->next_critic_in, &n->critic_target.cache);
  MinQ<float>(q_next, &b->min_q);
  b->y = 0.1f + 0.99f * (b->min_q - 0.01f * b->pi.log_prob).array();
  const MatF& q = n->critic.mlp.Forward(n->critic.p, b->critic_in, &n->critic.cache);
  TwinQLoss<float>(q, b->y, &b->d_q);
  n->critic.p.ZeroGrad();
  n->critic.mlp.Backward(&n->critic.p, &n->critic.cache, b->d_q, nullptr, GradMode::kParamsOnly);
  n->critic.adam.Step(&n->critic.p, lr);
  // Actor: L = E[alpha log pi(a~) - min Q(o, a~)].
  const MatF& trunk = n->actor.mlp.Forward(n->actor.p, b->obs, &n->actor.cache);
  SquashedGaussianSample<float>(trunk, b->eps, &b->pi);
  b->critic_in.bottomRows(2) = b->pi.action;
  const MatF& q_pi = n->critic.mlp.Forward(n->critic.p, b->critic_in, &n->critic.cache);
  MinQ<float>(q_pi, &b->min_q);
  b->d_min.setConstant(kBatch, -1.0f / kBatch);
  MinQBackward<float>(q_pi, b->d_min, &b->d_q);
  n->critic.mlp.Backward(&n->critic.p, &n->critic.cache, b->d_q, &b->d_in, GradMode::kInputOnly);
  b->d_action = b->d_in.bottomRows(2);
  b->d_logp.setConstant(kBatch, 0.01f / kBatch);
  SquashedGaussianBackward<float>(b->pi, b->d_action, b->d_logp, &b->d_trunk);
  n->actor.p.ZeroGrad();
  n->actor.mlp.Backward(&n->actor.p, &n->actor.cache, b->d_trunk, nullptr, GradMode::kParamsOnly);
  n->actor.adam.Step(&n->actor.p, lr);
  PolyakUpdate(n->critic.p, 0.005, &n->critic_target.p);
}

void BM_ActorCriticUpdate(benchmark::State& state) {
  AcNets nets;
  Rng rng(10);
  AcBatch batch(&rng);
  for (auto _ : state) {
    AcUpdate(&nets, &batch, 1e-4f);
    benchmark::DoNotOptimize(nets.actor.p.values().data());
  }
  SetFlops(state, nets.Flops());
}
BENCHMARK(BM_ActorCriticUpdate)->Unit(benchmark::kMicrosecond);

void BM_GemmActorCritic(benchmark::State& state) {
  Rng rng(11);
  const std::vector<int> actor{kObs, 256, 256, 4}, critic{3 * kObs + 6, 256, 256, 2};
  std::vector<GemmLayer> a1 = MakeGemm(actor, kBatch, &rng), a2 = a1;
  std::vector<GemmLayer> ct = MakeGemm(critic, kBatch, &rng), c1 = ct, c2 = ct, c3 = ct;
  double flops = 0;
  for (auto _ : state) {
    // critic update: actor fwd, target fwd, critic fwd+bwd(no dx)
    flops = RunGemm(&a1, false, false) + RunGemm(&ct, false, false) + RunGemm(&c1, true, false);
    // actor update: actor fwd+bwd(no dx), critic fwd + input-only bwd (= fwd + dx products)
    flops += RunGemm(&a2, true, false) + RunGemm(&c2, false, false);
    for (size_t k = 0; k < c3.size(); ++k) {
      c3[k].dx.noalias() = c3[k].w.transpose() * c3[k].dy;
      flops += 2.0 * c3[k].w.rows() * c3[k].w.cols() * kBatch;
    }
    benchmark::DoNotOptimize(c3.back().dx.data());
  }
  SetFlops(state, flops);
}
BENCHMARK(BM_GemmActorCritic)->Unit(benchmark::kMicrosecond);

// ---- (c) batch-1 actor forward (the rollout hot path): trunk + tanh(mu). ----

void BM_ActorForwardBatch1(benchmark::State& state) {
  Net actor(MlpConfig{{kObs, 256, 256, 4}, Activation::kRelu, false}, 12);
  Rng rng(13);
  const MatF obs = Random(&rng, kObs, 1);
  MatF action;
  for (auto _ : state) {
    const MatF& trunk = actor.mlp.Forward(actor.p, obs, &actor.cache);
    SquashedGaussianMode<float>(trunk, &action);
    benchmark::DoNotOptimize(action.data());
  }
  SetFlops(state, actor.mlp.ForwardFlops(1));
}
BENCHMARK(BM_ActorForwardBatch1)->Unit(benchmark::kNanosecond);

void BM_GemvActorBatch1(benchmark::State& state) {
  Rng rng(14);
  std::vector<GemmLayer> a = MakeGemm({kObs, 256, 256, 4}, 1, &rng);
  double flops = 0;
  for (auto _ : state) {
    flops = RunGemm(&a, false, false);
    benchmark::DoNotOptimize(a.back().y.data());
  }
  SetFlops(state, flops);
}
BENCHMARK(BM_GemvActorBatch1)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace cemrrl::nn

BENCHMARK_MAIN();
