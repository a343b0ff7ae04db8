// MR-Att-RL's value-based pieces (docs/behaviour.md §5.8): QNet gradients by finite
// differences, the greedy action is the table row of argmax Q, epsilon-greedy exploration
// and its behaviour log-prob, the epsilon of a policy follows its version, and the table
// index of a stored action is recovered exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "cemrrl/nn/discrete_actions.h"
#include "cemrrl/nn/policy.h"
#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;

DiscreteActions FiveActions() {
  DiscreteActions a;
  a.table = {{0.0f, 0.0f}, {0.5f, -1.0f}, {0.5f, 0.0f}, {0.5f, 1.0f}, {1.0f, 0.0f}};
  return a;
}

ActorConfig QConfig(bool attention) {
  ActorConfig c;
  c.head = PolicyHead::kEpsilonGreedyQ;
  c.actions = FiveActions();
  c.hidden = {8, 8};
  if (attention) {
    c.encoder.obs_dim = 9 + 3 * 10;
    c.encoder.attention = true;
    c.encoder.rows = 3;
    c.encoder.shape = {10, 8, 2, 16};
  } else {
    c.encoder.obs_dim = 6;
  }
  c.epsilon.start = 0.8;
  c.epsilon.end = 0.2;
  c.epsilon.decay_updates = 100;
  return c;
}

using testing::RandomObs;

// Q values of `policy`'s parameters for obs, from an independently built network.
Vector<float> QValues(Policy& policy, const std::vector<float>& obs) {
  ParamLayout layout;
  QNet<float> net(&layout, PolicyPrefix(policy.config()), policy.config());
  QCache<float> cache;
  const ConstMatrixMap<float> x(obs.data(), policy.obs_dim(), 1);
  return net.Forward(policy.params(), x, &cache).col(0);
}

// d/dtheta of L = sum(w . Q(obs)), both encoders.
TEST(QNet, GradientMatchesFiniteDifferences) {
  for (bool attention : {false, true}) {
    const ActorConfig config = QConfig(attention);
    ParamLayout layout;
    QNet<double> net(&layout, "q", config);
    ParamBuffer<double> p(layout);
    Rng rng(11);
    net.Init(&p, &rng);
    EXPECT_EQ(net.num_actions(), 5);
    const int n = 4;
    const MatD obs = testing::RandomMatrix(&rng, config.encoder.obs_dim, n);
    const MatD w = testing::RandomMatrix(&rng, 5, n);
    QCache<double> cache;
    auto loss = [&] { return net.Forward(p, obs, &cache).cwiseProduct(w).sum(); };
    loss();
    p.ZeroGrad();
    net.Backward(&p, &cache, w);
    const Eigen::VectorXd analytic = p.grads();
    const Eigen::VectorXd numeric = testing::NumericGrad(loss, p.values().data(), p.size());
    EXPECT_GT(analytic.norm(), 0.0);
    EXPECT_LT(testing::MaxRelError(analytic, numeric), 1e-6) << "attention " << attention;
  }
}

TEST(QPolicy, GreedyActionIsTheTableRowOfArgmaxQ) {
  for (bool attention : {false, true}) {
    Policy policy(QConfig(attention), 3);
    // Larger weights than the default init, so that the greedy row depends on the observation.
    Rng init(4);
    for (Eigen::Index k = 0; k < policy.params().size(); ++k) {
      policy.params().values()(k) = static_cast<float>(init.Normal());
    }
    std::map<int, int> chosen;
    for (uint64_t seed = 0; seed < 40; ++seed) {
      const std::vector<float> obs = RandomObs(policy.obs_dim(), 100 + seed);
      const Vector<float> q = QValues(policy, obs);
      Eigen::Index best = 0;
      q.maxCoeff(&best);
      float action[2], log_prob = 1;
      policy.Act(obs, nullptr, /*deterministic=*/true, action, &log_prob);
      EXPECT_EQ(action[0], policy.config().actions.table[best][0]) << seed;
      EXPECT_EQ(action[1], policy.config().actions.table[best][1]) << seed;
      EXPECT_EQ(log_prob, 0.0f);  // a greedy policy chooses its row with probability 1
      ++chosen[static_cast<int>(best)];
    }
    // Different observations lead to different rows: the check is not one constant row.
    EXPECT_GE(chosen.size(), 2u) << "attention " << attention;
  }
}

TEST(QPolicy, EpsilonGreedyExploresAtTheVersionsEpsilonWithItsLogProb) {
  Policy policy(QConfig(false), 5);
  EXPECT_DOUBLE_EQ(policy.epsilon(), 0.8);  // version 0 until weights arrive
  policy.SetVersion(50);
  EXPECT_DOUBLE_EQ(policy.epsilon(), 0.5);
  const std::vector<float> obs = RandomObs(policy.obs_dim(), 6);
  float greedy[2];
  policy.Act(obs, nullptr, true, greedy, nullptr);
  Rng rng(7);
  const int n = 20000;
  int greedy_count = 0;
  for (int t = 0; t < n; ++t) {
    float action[2], log_prob = 0;
    policy.Act(obs, &rng, false, action, &log_prob);
    const bool is_greedy = action[0] == greedy[0] && action[1] == greedy[1];
    greedy_count += is_greedy;
    // p(greedy) = 1 - eps + eps / 5 = 0.6, p(other) = eps / 5 = 0.1
    EXPECT_NEAR(log_prob, std::log(is_greedy ? 0.6 : 0.1), 1e-6);
  }
  const double sd = std::sqrt(0.6 * 0.4 / n);
  EXPECT_NEAR(static_cast<double>(greedy_count) / n, 0.6, 4 * sd);
  policy.SetVersion(1000);  // after the decay: epsilon_end
  EXPECT_DOUBLE_EQ(policy.epsilon(), 0.2);
}

TEST(QPolicy, FingerprintAndCheckpointPrefixDifferFromTheGaussianActor) {
  ActorConfig gaussian = QConfig(false);
  gaussian.head = PolicyHead::kSquashedGaussian;
  EXPECT_STREQ(PolicyPrefix(QConfig(false)), "q");
  EXPECT_STREQ(PolicyPrefix(gaussian), "actor");
  EXPECT_NE(Policy(QConfig(false)).fingerprint(), Policy(gaussian).fingerprint());
  EXPECT_EQ(ActorLayout(QConfig(true)).Fingerprint(), Policy(QConfig(true)).fingerprint());
}

TEST(DiscreteActions, IndexOfRecoversEveryRowAndTheNearestOne) {
  const DiscreteActions a = FiveActions();
  for (int k = 0; k < a.size(); ++k) EXPECT_EQ(a.IndexOf(a.table[k]), k);
  const float near_three[2] = {0.55f, 0.8f};
  EXPECT_EQ(a.IndexOf(near_three), 3);
}

TEST(DiscreteActions, ArgmaxTakesTheFirstMaximum) {
  Vector<double> q(4);
  q << 1.0, 3.0, -2.0, 3.0;
  EXPECT_EQ(Argmax<double>(q), 1);
}

}  // namespace
}  // namespace cemrrl::nn
