// nn::ObsEncoder / ActorNet / Policy: acting matches the squashed-Gaussian head, weight
// import checks fingerprints, attention obs layout and ActorNet gradients (double, FD).
#include "cemrrl/nn/policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "grad_check.h"

// Counts malloc calls while g_count_mallocs is set (glibc: interpose malloc, forward to
// __libc_malloc). Eigen and operator new both end in malloc.
extern "C" void* __libc_malloc(size_t size);
namespace {
bool g_count_mallocs = false;
long g_mallocs = 0;
}  // namespace
extern "C" void* malloc(size_t size) {
  if (g_count_mallocs) ++g_mallocs;
  return __libc_malloc(size);
}

namespace cemrrl::nn {
namespace {

using testing::MatD;

ActorConfig MlpActor(int obs_dim = 6) {
  ActorConfig c;
  c.encoder.obs_dim = obs_dim;
  c.hidden = {8, 8};
  return c;
}

ActorConfig AttActor() {
  ActorConfig c;
  c.encoder.obs_dim = 9 + 3 * 10;
  c.encoder.attention = true;
  c.encoder.rows = 3;
  c.encoder.shape = {10, 8, 2, 16};
  c.hidden = {8, 8};
  return c;
}

using testing::RandomObs;

// The trunk output of `policy`'s parameters for obs, from an independently built net.
Matrix<float> Trunk(Policy& policy, const std::vector<float>& obs) {
  ParamLayout layout;
  ActorNet<float> net(&layout, "actor", policy.config());
  ActorCache<float> cache;
  const ConstMatrixMap<float> x(obs.data(), policy.obs_dim(), 1);
  return net.Forward(policy.params(), x, &cache);
}

TEST(Policy, DeterministicActionIsTanhMu) {
  for (const ActorConfig& config : {MlpActor(), AttActor()}) {
    Policy policy(config, 1);
    const std::vector<float> obs = RandomObs(policy.obs_dim(), 2);
    float action[2], log_prob = 0;
    policy.Act(obs, nullptr, true, action, &log_prob);
    const Matrix<float> trunk = Trunk(policy, obs);
    EXPECT_NEAR(action[0], std::tanh(trunk(0, 0)), 1e-6);
    EXPECT_NEAR(action[1], std::tanh(trunk(1, 0)), 1e-6);
    EXPECT_TRUE(std::isfinite(log_prob));
  }
}

TEST(ActorNet, ZeroMeanOutputActsZeroAndKeepsSigma) {
  for (const ActorConfig& config : {MlpActor(), AttActor()}) {
    Policy policy(config, 3);
    ParamLayout layout;
    ActorNet<float> net(&layout, "actor", config);
    const std::vector<float> obs = RandomObs(policy.obs_dim(), 4);
    const Matrix<float> before = Trunk(policy, obs);
    ASSERT_GT(before.topRows(2).cwiseAbs().maxCoeff(), 1e-4f);  // a random init acts
    net.ZeroMeanOutput(&policy.params());
    const Matrix<float> after = Trunk(policy, obs);
    for (uint64_t k = 5; k < 10; ++k) {
      float action[2], log_prob = 0;
      policy.Act(RandomObs(policy.obs_dim(), k), nullptr, true, action, &log_prob);
      EXPECT_EQ(action[0], 0.0f);
      EXPECT_EQ(action[1], 0.0f);
    }
    EXPECT_EQ(after(2, 0), before(2, 0));  // log sigma untouched
    EXPECT_EQ(after(3, 0), before(3, 0));
  }
}

TEST(Policy, StochasticLogProbMatchesTheHead) {
  Policy policy(MlpActor(), 3);
  const std::vector<float> obs = RandomObs(policy.obs_dim(), 4);
  Rng rng(5);
  const Matrix<float> trunk = Trunk(policy, obs);
  double mean0 = 0;
  const int n = 2000;
  for (int t = 0; t < n; ++t) {
    float action[2], log_prob = 0;
    policy.Act(obs, &rng, false, action, &log_prob);
    ASSERT_LT(std::abs(action[0]), 1.0f);
    // log pi of the returned action under the same head
    Matrix<float> u(2, 1);
    u << std::atanh(action[0]), std::atanh(action[1]);
    RowVector<float> lp;
    SquashedGaussianLogProb<float>(trunk, u, &lp);
    EXPECT_NEAR(log_prob, lp(0), 2e-3 * std::max(1.0f, std::abs(lp(0))));
    mean0 += std::atanh(action[0]) / n;
  }
  // E[u] = mu (stochastic, 4 sigma of the sample mean)
  const double sigma = std::exp(std::clamp<double>(trunk(2, 0), -20, 2));
  EXPECT_NEAR(mean0, trunk(0, 0), 4 * sigma / std::sqrt(n));
}

// MLP policy only: the attention encoder still allocates a few small buffers per call.
TEST(Policy, MlpActDoesNotAllocateAfterTheFirstCall) {
  ActorConfig paper;  // 79 -> 256 -> 256 -> 4
  paper.encoder.obs_dim = 79;
  for (const ActorConfig& config : {MlpActor(), paper}) {
    Policy policy(config, 1);
    const std::vector<float> obs = RandomObs(policy.obs_dim(), 2);
    Rng rng(3);
    float action[2], log_prob = 0;
    policy.Act(obs, &rng, false, action, &log_prob);
    g_mallocs = 0;
    g_count_mallocs = true;
    for (int t = 0; t < 10; ++t) policy.Act(obs, &rng, t % 2 == 0, action, &log_prob);
    g_count_mallocs = false;
    EXPECT_EQ(g_mallocs, 0) << "obs_dim " << config.encoder.obs_dim;
  }
}

TEST(Policy, LoadValuesCopiesWeightsAndChecksFingerprint) {
  Policy a(MlpActor(), 1), b(MlpActor(), 2);
  const std::vector<float> obs = RandomObs(a.obs_dim(), 6);
  float act_a[2], act_b[2];
  a.Act(obs, nullptr, true, act_a, nullptr);
  b.Act(obs, nullptr, true, act_b, nullptr);
  EXPECT_NE(act_a[0], act_b[0]);
  ASSERT_TRUE(b.LoadValues(a.values(), a.fingerprint()).ok());
  b.Act(obs, nullptr, true, act_b, nullptr);
  EXPECT_EQ(act_a[0], act_b[0]);
  EXPECT_EQ(act_a[1], act_b[1]);

  Policy other(MlpActor(7), 1);  // different shape -> different fingerprint
  EXPECT_NE(other.fingerprint(), a.fingerprint());
  EXPECT_FALSE(b.LoadValues(other.values(), other.fingerprint()).ok());
  EXPECT_FALSE(b.LoadValues(a.values().first(a.values().size() - 1), a.fingerprint()).ok());
  EXPECT_EQ(ActorLayout(MlpActor()).Fingerprint(), a.fingerprint());
  EXPECT_NE(Policy(AttActor()).fingerprint(), a.fingerprint());
}

TEST(ObsEncoder, AttentionIsInvariantToRowOrderAndKeepsSelf) {
  const ActorConfig c = AttActor();
  ParamLayout layout;
  ObsEncoder<double> enc(&layout, "enc", c.encoder);
  ParamBuffer<double> p(layout);
  Rng rng(7);
  enc.Init(&p, &rng);
  EXPECT_EQ(enc.out_dim(), 9 + 8);
  MatD obs = testing::RandomMatrix(&rng, c.encoder.obs_dim, 2);
  MatD swapped = obs;  // sample 0 with rows 0 and 2 exchanged
  swapped.col(0).segment(9, 10) = obs.col(0).segment(29, 10);
  swapped.col(0).segment(29, 10) = obs.col(0).segment(9, 10);
  ObsEncoderCache<double> cache;
  MatD f1, f2;
  enc.Forward(p, obs, &f1, &cache);
  enc.Forward(p, swapped, &f2, &cache);
  EXPECT_LT((f1 - f2).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(f1.topRows(9) == obs.topRows(9));
  EXPECT_GT((f1.col(0) - f1.col(1)).norm(), 1e-6);
}

// d/dtheta of L = sum(w_a . action) + sum(w_l . log_prob) with fixed eps, by central
// differences, for both encoders.
TEST(ActorNet, GradientMatchesFiniteDifferences) {
  for (const ActorConfig& config : {MlpActor(), AttActor()}) {
    ParamLayout layout;
    ActorNet<double> net(&layout, "actor", config);
    ParamBuffer<double> p(layout);
    Rng rng(8);
    net.Init(&p, &rng);
    const int n = 3;
    const MatD obs = testing::RandomMatrix(&rng, config.encoder.obs_dim, n);
    const MatD eps = testing::RandomMatrix(&rng, 2, n);
    const MatD w_a = testing::RandomMatrix(&rng, 2, n);
    const RowVector<double> w_l = testing::RandomMatrix(&rng, 1, n);
    ActorCache<double> cache;
    auto loss = [&] {
      net.Sample(p, obs, eps, &cache);
      return cache.dist.action.cwiseProduct(w_a).sum() + cache.dist.log_prob.dot(w_l);
    };
    loss();
    p.ZeroGrad();
    net.Backward(&p, &cache, w_a, w_l);
    const Eigen::VectorXd analytic = p.grads();
    const Eigen::VectorXd numeric = testing::NumericGrad(loss, p.values().data(), p.size());
    EXPECT_LT(testing::MaxRelError(analytic, numeric), 1e-6) << config.encoder.attention;
  }
}

}  // namespace
}  // namespace cemrrl::nn
