// MultiRobotSac update cost at the paper's sizes (docs/behaviour.md §5.1): batch 256, 256-256 MLPs,
// 3 robots. MLP view: obs = 9 + 7 rows x 10 = 79 (2 robots + K = 5 pedestrians); attention
// view: 9 + 7 rows x 10 with the -Att encoders. Reports ms per full Update (3 robots) and
// per robot (critic + actor + temperature + Polyak).
#include <benchmark/benchmark.h>

#include <vector>

#include "cemrrl/nn/attention.h"

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/sac.h"
#include "cemrrl/nn/policy.h"

namespace cemrrl::learner {
namespace {

constexpr int kBatch = 256;
constexpr int kRows = 7;  // 2 other robots + 5 pedestrians

SacOptions BenchOptions(bool attention) {
  SacOptions o;
  o.dims.obs_dim = 9 + kRows * 10;
  o.dims.att_rows = attention ? kRows : 0;
  o.attention = attention;
  o.gamma_step = 0.99;
  return o;
}

Batch RandomBatch(const SacOptions& o, int b, uint64_t seed) {
  Rng rng(seed);
  auto fill = [&rng](nn::Matrix<float>* m, int rows, int cols, double lo, double hi) {
    m->resize(rows, cols);
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < rows; ++i) (*m)(i, j) = static_cast<float>(rng.Uniform(lo, hi));
  };
  Batch batch;
  for (int k = 0; k < kRobots; ++k) {
    fill(&batch.obs[k], o.dims.obs_dim, b, -1, 1);
    fill(&batch.next_obs[k], o.dims.obs_dim, b, -1, 1);
  }
  fill(&batch.joint, 1, b, 0, 0);
  fill(&batch.next_joint, 1, b, 0, 0);
  fill(&batch.action, kJointAction, b, -1, 1);
  fill(&batch.log_prob, kRobots, b, -3, 0);
  fill(&batch.reward, kRobots, b, -1, 1);
  batch.r_int = nn::RowVector<float>::Zero(b);
  batch.terminated = nn::RowVector<float>::Zero(b);
  batch.success = nn::RowVector<float>::Zero(b);
  batch.truncated = nn::RowVector<float>::Zero(b);
  for (int j = 0; j < b; j += 50) batch.terminated(j) = 1;
  return batch;
}

// 2 flops per multiply-add of one dense net's forward over `batch` samples.
double DenseFlops(const std::vector<int>& sizes, int batch) {
  double flops = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) flops += 2.0 * sizes[l] * sizes[l + 1] * batch;
  return flops;
}

// Products of one full Update (3 robots, next actions included; Adam, losses and
// elementwise work not counted). A forward costs F; a backward with parameter gradients
// 2F less the first layer's input gradient when nothing consumes it (an MLP on the raw
// observation, or the encoder's embed); the actor loss's dQ/da through the frozen critic
// (input gradients only) F. With attention, the critic runs its one encoder over all 3
// robots' observations (3B samples) three times per robot: target, critic loss (with its
// backward) and actor loss; the actor's encoder runs on its B samples.
double UpdateFlops(const SacOptions& o, int b) {
  const bool att = o.attention;
  const int feature = att ? o.dims.self_dim + o.attention_shape.model_dim : o.dims.obs_dim;
  std::vector<int> actor = {feature};
  actor.insert(actor.end(), o.actor_hidden.begin(), o.actor_hidden.end());
  actor.push_back(2 * kActionDim);
  std::vector<int> critic = {kRobots * feature + kJointAction};
  critic.insert(critic.end(), o.critic_hidden.begin(), o.critic_hidden.end());
  critic.push_back(2);
  const double first_dx_actor = att ? 0.0 : 2.0 * actor[0] * actor[1] * b;
  const double first_dx_critic = att ? 0.0 : 2.0 * critic[0] * critic[1] * b;
  const double actor_fwd = DenseFlops(actor, b), critic_fwd = DenseFlops(critic, b);
  double per_robot = 3 * critic_fwd + (2 * critic_fwd - first_dx_critic) + critic_fwd +
                     actor_fwd + (2 * actor_fwd - first_dx_actor);
  double next_actions = kRobots * actor_fwd;
  if (att) {
    nn::ParamLayout layout;
    const nn::AttentionEncoder<float> enc(&layout, "enc", o.attention_shape);
    const int rows = o.dims.att_rows;
    const nn::AttentionShape& s = o.attention_shape;
    const double embed_dx_per_sample = 2.0 * rows * s.in_dim * s.model_dim;
    auto train = [&](int samples) {
      return 3 * enc.ForwardFlops(samples, rows) - embed_dx_per_sample * samples;
    };
    per_robot += 2 * enc.ForwardFlops(kRobots * b, rows) + train(kRobots * b) + train(b);
    next_actions += kRobots * enc.ForwardFlops(b, rows);
  }
  return kRobots * per_robot + next_actions;
}

void BM_SacUpdate(benchmark::State& state) {
  const bool attention = state.range(0) != 0;
  const SacOptions o = BenchOptions(attention);
  MultiRobotSac sac(o);
  const Batch batch = RandomBatch(o, kBatch, 1);
  sac.Update(batch, 3e-4, 0.01);  // warm-up: caches sized
  for (auto _ : state) {
    auto stats = sac.Update(batch, 3e-4, 0.01);
    benchmark::DoNotOptimize(stats);
  }
  state.SetLabel(attention ? "attention" : "mlp");
  const double flops = UpdateFlops(o, kBatch);
  state.counters["GFLOP"] = flops * 1e-9;
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
// Time = ms per full Update (3 robots); divide by 3 for one robot's update.
BENCHMARK(BM_SacUpdate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One robot's critic step + actor step alone (no next-action sampling, no Adam).
void BM_SacRobotLosses(benchmark::State& state) {
  const bool attention = state.range(0) != 0;
  const SacOptions o = BenchOptions(attention);
  MultiRobotSac sac(o);
  const Batch batch = RandomBatch(o, kBatch, 2);
  SacInputs<float> in;
  SacScratch<float> s;
  FillSacInputs(batch, &in);
  std::array<SacAgent<float>, kRobots> agents = {sac.agent(0), sac.agent(1), sac.agent(2)};
  SampleNextActions(agents, sac.rng(), &in, &s);
  nn::Matrix<float> eps = nn::Matrix<float>::Zero(kActionDim, kBatch);
  nn::FillStandardNormal(sac.rng(), &eps);
  float mean_q = 0, mean_lp = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CriticLoss<float>(o, 0, in, &agents[0], &s, &mean_q));
    benchmark::DoNotOptimize(ActorLoss<float>(0, in, eps, 0.01f, &agents[0], &s, &mean_lp));
  }
  state.SetLabel(attention ? "attention" : "mlp");
}
BENCHMARK(BM_SacRobotLosses)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// nn::Policy::Act at batch 1 (the actor process' per-step cost), stochastic.
void BM_PolicyAct(benchmark::State& state) {
  const bool attention = state.range(0) != 0;
  nn::Policy policy(MakeActorConfig(BenchOptions(attention)), 1);
  Rng rng(3);
  std::vector<float> obs(policy.obs_dim());
  for (float& x : obs) x = static_cast<float>(rng.Uniform(-1, 1));
  float action[2], log_prob = 0;
  policy.Act(obs, &rng, false, action, &log_prob);
  for (auto _ : state) {
    policy.Act(obs, &rng, false, action, &log_prob);
    benchmark::DoNotOptimize(action);
  }
  state.SetLabel(attention ? "attention" : "mlp");
}
BENCHMARK(BM_PolicyAct)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cemrrl::learner

BENCHMARK_MAIN();
