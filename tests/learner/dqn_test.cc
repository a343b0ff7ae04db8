// MultiRobotDqn, MR-Att-RL's learner (docs/behaviour.md §5.8): the Double DQN target against
// a plain per-sample recomputation, the loss's finite-difference gradient (double), the hard
// target copy, the discrete action sets, and a toy problem the greedy Q-policy must solve
// better than a random policy.
#include "cemrrl/learner/dqn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cemrrl/nn/loss.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::learner {
namespace {

using MatD = nn::Matrix<double>;
using RowD = nn::RowVector<double>;

nn::DiscreteActions FourActions() {
  nn::DiscreteActions a;
  a.table = {{0.0f, 0.0f}, {1.0f, -1.0f}, {1.0f, 0.0f}, {1.0f, 1.0f}};
  return a;
}

DqnOptions TinyOptions(bool attention) {
  DqnOptions o;
  o.dims.obs_dim = attention ? 9 + 2 * 10 : 4;
  o.dims.att_rows = attention ? 2 : 0;
  o.attention = attention;
  o.attention_shape = {10, 8, 2, 16};
  o.hidden = {6, 5};
  o.actions = FourActions();
  o.gamma_step = 0.9;
  o.reward_scale = 2.0;
  o.huber_delta = 0.7;
  return o;
}

MatD Random(Rng* rng, int rows, int cols, double lo, double hi) {
  MatD m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng->Uniform(lo, hi);
  return m;
}

DqnInputs<double> MakeInputs(const DqnOptions& o, int b, uint64_t seed) {
  Rng rng(seed);
  DqnInputs<double> in;
  in.obs = Random(&rng, o.dims.obs_dim, b, -1, 1);
  in.next_obs = Random(&rng, o.dims.obs_dim, b, -1, 1);
  in.action.resize(b);
  for (int& a : in.action) a = static_cast<int>(rng.UniformInt(o.actions.size()));
  in.reward = Random(&rng, 1, b, -1, 1);
  in.terminated = RowD::Zero(b);
  in.success = RowD::Zero(b);
  in.terminated(1) = 1;  // a collision
  in.terminated(2) = 1;  // the leader's success
  in.success(2) = 1;
  return in;
}

// An agent whose target network is not its online network, so that choosing a* with the
// online net and valuing it with the target net differs from either alone.
DqnAgent<double> MakeAgent(const DqnOptions& o, uint64_t seed) {
  Rng rng(seed);
  DqnAgent<double> a = MakeDqnAgent<double>(o, &rng);
  for (Eigen::Index k = 0; k < a.target.size(); ++k) a.target.values()(k) += 0.3 * rng.Normal();
  return a;
}

nn::Vector<double> QOf(const DqnAgent<double>& a, const nn::ParamBuffer<double>& p,
                       const MatD& obs, int j) {
  nn::QCache<double> fresh;
  return a.q.Forward(p, obs.col(j), &fresh).col(0);
}

int ArgmaxOf(const nn::Vector<double>& q) {
  return static_cast<int>(std::max_element(q.data(), q.data() + q.size()) - q.data());
}

TEST(DoubleDqnTarget, MatchesAPlainPerSampleRecomputation) {
  for (bool attention : {false, true}) {
    for (bool followers_go_on : {false, true}) {
      DqnOptions o = TinyOptions(attention);
      o.followers_bootstrap_at_goal = followers_go_on;
      const int b = 24;
      const DqnInputs<double> in = MakeInputs(o, b, 3);
      DqnAgent<double> agent = MakeAgent(o, 4);
      int online_and_target_disagree = 0;
      for (int robot : {0, 1}) {
        SCOPED_TRACE("attention " + std::to_string(attention) + " followers_go_on " +
                     std::to_string(followers_go_on) + " robot " + std::to_string(robot));
        DqnScratch<double> s;
        DoubleDqnTarget(o, robot, in, agent, &s);
        ASSERT_EQ(s.target_q.cols(), b);
        for (int j = 0; j < b; ++j) {
          const nn::Vector<double> online = QOf(agent, agent.params, in.next_obs, j);
          const nn::Vector<double> target = QOf(agent, agent.target, in.next_obs, j);
          const int chosen = ArgmaxOf(online);
          online_and_target_disagree += chosen != ArgmaxOf(target);
          const bool done = in.terminated(j) > 0 &&
                            !(followers_go_on && robot > 0 && in.success(j) > 0);
          const double y = 2.0 * in.reward(j) + (done ? 0.0 : 0.9 * target(chosen));
          EXPECT_NEAR(s.target_q(j), y, 1e-12) << "sample " << j;
        }
        // Collision: reward only. Success: reward only, unless a follower goes on.
        EXPECT_DOUBLE_EQ(s.target_q(1), 2.0 * in.reward(1));
        if (!(followers_go_on && robot > 0)) {
          EXPECT_DOUBLE_EQ(s.target_q(2), 2.0 * in.reward(2));
        } else {
          EXPECT_NE(s.target_q(2), 2.0 * in.reward(2));
        }
        // The loss is the Huber mean of Q(o, a) - y on the stored actions.
        double mean_q = 0;
        DqnScratch<double> s2;
        const double loss = DqnLoss(o, robot, in, &agent, &s2, &mean_q);
        double want = 0, want_q = 0;
        for (int j = 0; j < b; ++j) {
          const double q = QOf(agent, agent.params, in.obs, j)(in.action[j]);
          const double e = std::abs(q - s.target_q(j));
          want += (e <= 0.7 ? 0.5 * e * e : 0.7 * (e - 0.35)) / b;
          want_q += q / b;
        }
        EXPECT_NEAR(loss, want, 1e-12);
        EXPECT_NEAR(mean_q, want_q, 1e-12);
      }
      // Otherwise the test could not tell Double DQN from max over the target network.
      EXPECT_GT(online_and_target_disagree, 0);
    }
  }
}

TEST(DqnLoss, GradientMatchesFiniteDifferences) {
  for (bool attention : {false, true}) {
    const DqnOptions o = TinyOptions(attention);
    const DqnInputs<double> in = MakeInputs(o, 7, 5);
    DqnAgent<double> agent = MakeAgent(o, 6);
    DqnScratch<double> s;
    DqnLoss<double>(o, 0, in, &agent, &s, nullptr);
    const Eigen::VectorXd analytic = agent.params.grads();
    // The target y is a constant of the step (semi-gradient): online parameters reach it only
    // through argmax, which is piecewise constant.
    double* x = agent.params.values().data();
    Eigen::VectorXd numeric(agent.params.size());
    for (Eigen::Index k = 0; k < numeric.size(); ++k) {
      const double keep = x[k], h = 1e-6;
      x[k] = keep + h;
      DqnScratch<double> up_s;
      const double up = DqnLoss<double>(o, 0, in, &agent, &up_s, nullptr);
      x[k] = keep - h;
      DqnScratch<double> down_s;
      const double down = DqnLoss<double>(o, 0, in, &agent, &down_s, nullptr);
      x[k] = keep;
      numeric(k) = (up - down) / (2 * h);
    }
    EXPECT_GT(analytic.norm(), 0.0);
    double worst = 0;
    for (Eigen::Index k = 0; k < numeric.size(); ++k) {
      worst = std::max(worst, std::abs(analytic(k) - numeric(k)) /
                                  std::max({1.0, std::abs(analytic(k)), std::abs(numeric(k))}));
    }
    EXPECT_LT(worst, 1e-6) << "attention " << attention;
  }
}

// A batch of B random transitions in the learner's layout (obs_dim rows per robot).
Batch RandomBatch(const DqnOptions& o, int b, Rng* rng) {
  Batch batch;
  for (int r = 0; r < kRobots; ++r) {
    batch.obs[r] = Random(rng, o.dims.obs_dim, b, -1, 1).cast<float>();
    batch.next_obs[r] = Random(rng, o.dims.obs_dim, b, -1, 1).cast<float>();
  }
  batch.joint = nn::Matrix<float>::Zero(1, b);
  batch.action.resize(kJointAction, b);
  for (int j = 0; j < b; ++j) {
    for (int r = 0; r < kRobots; ++r) {
      const auto& row = o.actions.table[rng->UniformInt(o.actions.size())];
      batch.action(2 * r, j) = row[0];
      batch.action(2 * r + 1, j) = row[1];
    }
  }
  batch.reward = Random(rng, kRobots, b, -1, 1).cast<float>();
  batch.terminated = nn::RowVector<float>::Zero(b);
  batch.success = nn::RowVector<float>::Zero(b);
  return batch;
}

TEST(MultiRobotDqn, TargetIsAHardCopyAfterEveryIntervalUpdates) {
  DqnOptions o = TinyOptions(false);
  o.target_update_interval = 3;
  MultiRobotDqn dqn(o);
  const nn::Vector<float> initial = dqn.agent(2).target.values();
  EXPECT_EQ(initial, dqn.agent(2).params.values());
  Rng rng(8);
  const Batch batch = RandomBatch(o, 16, &rng);
  for (int u = 1; u <= 6; ++u) {
    const auto stats = dqn.Update(batch, 1e-2);
    EXPECT_GT(stats[2].td_loss, 0.0);
    const bool copied = u % 3 == 0;
    EXPECT_EQ(dqn.agent(2).target.values() == dqn.agent(2).params.values(), copied) << u;
    if (u < 3) EXPECT_EQ(dqn.agent(2).target.values(), initial) << u;
  }
  EXPECT_EQ(dqn.updates(), 6);
  EXPECT_TRUE(dqn.CheckFinite().ok());
}

TEST(DiscreteActionsFor, UnicycleStopPlusExponentialSpeedsTimesTurnRates) {
  Result<sim::WorldModel> world = sim::MakeScenario("circle_crossing(profile=paper)");
  ASSERT_TRUE(world.ok());
  const nn::DiscreteActions a = DiscreteActionsFor(*world, 5, 7, 16);
  ASSERT_EQ(a.size(), 1 + 5 * 7);
  EXPECT_EQ(a.table[0][0], 0.0f);
  EXPECT_EQ(a.table[0][1], 0.0f);
  // CrowdNav's speeds: (e^(k/5) - 1) / (e - 1) of v_max.
  EXPECT_NEAR(a.table[1][0], (std::exp(0.2) - 1) / (std::numbers::e - 1), 1e-7);
  EXPECT_FLOAT_EQ(a.table[35][0], 1.0f);
  EXPECT_FLOAT_EQ(a.table[1][1], -1.0f);  // -w_max
  EXPECT_FLOAT_EQ(a.table[4][1], 0.0f);   // straight
  EXPECT_FLOAT_EQ(a.table[7][1], 1.0f);   // +w_max
  for (const auto& row : a.table) {
    EXPECT_GE(row[0], 0.0f);  // no reversing
    EXPECT_LE(std::abs(row[1]), 1.0f);
  }
}

TEST(DiscreteActionsFor, HolonomicRowsMapToTheirSpeedsThroughTheGain) {
  Result<sim::WorldModel> world = sim::MakeScenario("circle_crossing(profile=reference)");
  ASSERT_TRUE(world.ok());
  ASSERT_EQ(world->kinematics, sim::Kinematics::kHolonomic);
  const nn::DiscreteActions a = DiscreteActionsFor(*world, 5, 7, 16);
  ASSERT_EQ(a.size(), 1 + 5 * 16);
  const double gain = world->holonomic_gain;
  // The last speed's rows command v_max in 16 directions: |gain a| = 1.
  for (int h = 0; h < 16; ++h) {
    const auto& row = a.table[1 + 4 * 16 + h];
    EXPECT_NEAR(gain * std::hypot(row[0], row[1]), 1.0, 1e-6) << h;
  }
  EXPECT_NEAR(a.table[1 + 4 * 16][0] * gain, 1.0, 1e-6);  // heading 0: +x
}

// A toy problem: obs x in [-1, 1]^4, the reward of action k is x_k, and the episode goes on
// to a random next state (never terminal), so Q(x, k) = x_k + gamma V carries a bootstrapped
// offset the target networks must get right for argmax to stay x's. The greedy policy of the
// trained Q-network must earn clearly more than a uniformly random policy on fresh states.
TEST(MultiRobotDqn, LearnsAToyProblemBetterThanRandom) {
  DqnOptions o = TinyOptions(false);
  o.hidden = {32, 32};
  o.gamma_step = 0.5;
  o.reward_scale = 1.0;
  o.target_update_interval = 20;
  MultiRobotDqn dqn(o);
  Rng rng(9);
  const int b = 64;
  for (int u = 0; u < 1500; ++u) {
    Batch batch = RandomBatch(o, b, &rng);
    for (int r = 0; r < kRobots; ++r) {
      for (int j = 0; j < b; ++j) {
        const float action[2] = {batch.action(2 * r, j), batch.action(2 * r + 1, j)};
        const int k = o.actions.IndexOf(action);
        batch.reward(r, j) = batch.obs[r](k, j);
      }
    }
    dqn.Update(batch, 3e-3);
  }
  nn::Policy greedy(dqn.policy_config());
  ASSERT_TRUE(greedy.LoadValues({dqn.agent(0).params.values().data(),
                                 static_cast<size_t>(dqn.agent(0).params.size())},
                                dqn.agent(0).params.fingerprint())
                  .ok());
  double trained = 0, random = 0, best = 0;
  const int tests = 500;
  for (int t = 0; t < tests; ++t) {
    std::vector<float> x(4);
    for (float& v : x) v = static_cast<float>(rng.Uniform(-1, 1));
    float action[2];
    greedy.Act(x, nullptr, true, action, nullptr);
    trained += x[o.actions.IndexOf(action)] / tests;
    random += x[rng.UniformInt(4)] / tests;
    best += *std::max_element(x.begin(), x.end()) / tests;
  }
  // E[max of 4 uniforms on [-1, 1]] = 0.6, E[one of them] = 0.
  EXPECT_GT(trained, random + 0.3) << "trained " << trained << " random " << random
                                   << " best " << best;
  EXPECT_GT(trained, 0.8 * best);
}

}  // namespace
}  // namespace cemrrl::learner
