// MultiRobotSac and its losses (docs/behaviour.md §5.2): hand-recomputed critic targets, finite-difference
// gradients (double), temperature direction, Polyak, the CEMRRL entropy-in-reward switch,
// determinism and a one-step bandit that must be learned.
#include "cemrrl/learner/sac.h"

#include <gtest/gtest.h>

#include <limits>

#include <algorithm>
#include <cmath>
#include <functional>
#include <tuple>

#include "cemrrl/nn/policy.h"

namespace cemrrl::learner {
namespace {

using MatD = nn::Matrix<double>;
using RowD = nn::RowVector<double>;

SacOptions TinyOptions(bool attention = false) {
  SacOptions o;
  o.dims.obs_dim = attention ? 9 + 2 * 10 : 3;
  o.dims.att_rows = attention ? 2 : 0;
  o.attention = attention;
  o.attention_shape = {10, 8, 2, 16};
  o.actor_hidden = {5, 4};
  o.critic_hidden = {6, 5};
  o.gamma_step = 0.9;
  o.reward_scale = 2.0;
  o.initial_alpha = 0.3;
  o.intrinsic_coef = 0.5;
  return o;
}

std::array<SacAgent<double>, kRobots> MakeAgents(const SacOptions& o, uint64_t seed) {
  Rng rng(seed);
  std::array<SacAgent<double>, kRobots> agents;
  for (SacAgent<double>& a : agents) a = MakeSacAgent<double>(o, &rng);
  return agents;
}

MatD Random(Rng* rng, int rows, int cols, double lo, double hi) {
  MatD m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng->Uniform(lo, hi);
  return m;
}

SacInputs<double> MakeInputs(const SacOptions& o, int b, uint64_t seed) {
  Rng rng(seed);
  SacInputs<double> in;
  in.obs = Random(&rng, o.dims.obs_dim, kRobots * b, -1, 1);
  in.next_obs = Random(&rng, o.dims.obs_dim, kRobots * b, -1, 1);
  in.action = Random(&rng, kJointAction, b, -0.9, 0.9);
  in.reward = Random(&rng, kRobots, b, -1, 1);
  in.r_int = Random(&rng, 1, b, 0, 1);
  in.terminated = RowD::Zero(b);
  for (int j = 0; j < b; j += 2) in.terminated(j) = 1.0;
  in.success = RowD::Zero(b);
  for (int j = 0; j < b; j += 4) in.success(j) = 1.0;  // every other terminal is a success
  in.next_action = Random(&rng, kJointAction, b, -0.9, 0.9);
  in.next_log_prob = Random(&rng, kRobots, b, -3, 1);
  return in;
}

// Straightforward MLP critic (no cemrrl_nn code): Q1, Q2 of sample j, reading the weights by
// name from the layout.
std::array<double, 2> ManualQ(const nn::ParamBuffer<double>& p, const MatD& obs,
                              const MatD& action, int j) {
  const int b = static_cast<int>(action.cols());
  Eigen::VectorXd x(kRobots * obs.rows() + kJointAction);
  for (int k = 0; k < kRobots; ++k) x.segment(k * obs.rows(), obs.rows()) = obs.col(k * b + j);
  x.tail(kJointAction) = action.col(j);
  for (int l = 0;; ++l) {
    const int w = p.layout().Find("critic.mlp.l" + std::to_string(l) + ".weight");
    if (w < 0) break;
    const int bias = p.layout().Find("critic.mlp.l" + std::to_string(l) + ".bias");
    Eigen::VectorXd y = Eigen::VectorXd::Zero(p.value(w).rows());
    for (int r = 0; r < y.size(); ++r) {
      y(r) = p.value(bias)(r, 0);
      for (int c = 0; c < x.size(); ++c) y(r) += p.value(w)(r, c) * x(c);
    }
    const bool last = p.layout().Find("critic.mlp.l" + std::to_string(l + 1) + ".weight") < 0;
    if (!last) y = y.cwiseMax(0.0);
    x = y;
  }
  return {x(0), x(1)};
}

Eigen::VectorXd NumericGrad(const std::function<double()>& f, Eigen::VectorXd* x) {
  Eigen::VectorXd g(x->size());
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < x->size(); ++i) {
    const double keep = (*x)(i);
    (*x)(i) = keep + h;
    const double up = f();
    (*x)(i) = keep - h;
    const double down = f();
    (*x)(i) = keep;
    g(i) = (up - down) / (2 * h);
  }
  return g;
}

double MaxRelError(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double worst = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double scale = std::max({1.0, std::abs(a(i)), std::abs(b(i))});
    worst = std::max(worst, std::abs(a(i) - b(i)) / scale);
  }
  return worst;
}

// ------------------------------------------------------------------ critic target

void CheckCriticTarget(bool entropy_in_reward) {
  SacOptions o = TinyOptions();
  o.entropy_in_reward = entropy_in_reward;
  auto agents = MakeAgents(o, 1);
  // A target that differs from the online critic, so the test sees which one is used.
  agents[1].target_params.values() *= 1.3;
  const SacInputs<double> in = MakeInputs(o, 4, 2);
  SacScratch<double> s;
  double mean_q = 0;
  const double loss = CriticLoss<double>(o, 1, in, &agents[1], &s, &mean_q);

  double want_loss = 0, want_mean_q = 0;
  for (int j = 0; j < 4; ++j) {
    const auto qn = ManualQ(agents[1].target_params, in.next_obs, in.next_action, j);
    double next_value = std::min(qn[0], qn[1]);
    if (!entropy_in_reward) next_value -= 0.3 * in.next_log_prob(1, j);  // alpha_1 = 0.3
    const double y = 2.0 * (in.reward(1, j) + 0.5 * in.r_int(j)) +
                     (1.0 - in.terminated(j)) * 0.9 * next_value;
    EXPECT_NEAR(s.target_q(j), y, 1e-12) << "sample " << j;
    const auto q = ManualQ(agents[1].critic_params, in.obs, in.action, j);
    want_loss += ((q[0] - y) * (q[0] - y) + (q[1] - y) * (q[1] - y)) / 4;
    want_mean_q += std::min(q[0], q[1]) / 4;
  }
  EXPECT_NEAR(loss, want_loss, 1e-12);
  EXPECT_NEAR(mean_q, want_mean_q, 1e-12);
}

TEST(SacCriticLoss, TargetMatchesHandRecomputationSac) { CheckCriticTarget(false); }
TEST(SacCriticLoss, TargetMatchesHandRecomputationEntropyInReward) { CheckCriticTarget(true); }

TEST(SacCriticLoss, EntropyInRewardDropsExactlyTheAlphaLogPiTerm) {
  SacOptions sac = TinyOptions();
  SacOptions cem = sac;
  cem.entropy_in_reward = true;
  auto agents = MakeAgents(sac, 3);
  const SacInputs<double> in = MakeInputs(sac, 6, 4);
  SacScratch<double> s1, s2;
  double q = 0;
  CriticLoss<double>(sac, 2, in, &agents[2], &s1, &q);
  CriticLoss<double>(cem, 2, in, &agents[2], &s2, &q);
  for (int j = 0; j < 6; ++j) {
    // y_cem - y_sac = (1 - d) gamma alpha log pi'
    const double diff = (1 - in.terminated(j)) * 0.9 * 0.3 * in.next_log_prob(2, j);
    EXPECT_NEAR(s2.target_q(j) - s1.target_q(j), diff, 1e-12);
  }
}

TEST(SacCriticLoss, TruncatedIsNotTerminal) {
  const SacOptions o = TinyOptions();
  auto agents = MakeAgents(o, 5);
  SacInputs<double> in = MakeInputs(o, 4, 6);
  in.terminated.setZero();
  SacScratch<double> s;
  double q = 0;
  CriticLoss<double>(o, 0, in, &agents[0], &s, &q);
  // Without termination every target bootstraps: y - s r differs from 0.
  for (int j = 0; j < 4; ++j) {
    EXPECT_GT(std::abs(s.target_q(j) - 2.0 * (in.reward(0, j) + 0.5 * in.r_int(j))), 1e-6);
  }
}

// followers_bootstrap_at_goal: a follower's target bootstraps at the leader's success as if
// the step were not terminal; at a collision it stays terminal; the leader's never changes.
TEST(SacCriticLoss, FollowersBootstrapThroughTheLeadersSuccessOnly) {
  const SacOptions plain = TinyOptions();
  SacOptions goal = plain;
  goal.followers_bootstrap_at_goal = true;
  auto agents = MakeAgents(plain, 9);
  const SacInputs<double> in = MakeInputs(plain, 8, 10);
  SacInputs<double> open = in;
  open.terminated.setZero();
  for (int i = 0; i < kRobots; ++i) {
    SacScratch<double> s_plain, s_goal, s_open;
    double q = 0;
    CriticLoss<double>(plain, i, in, &agents[i], &s_plain, &q);
    CriticLoss<double>(goal, i, in, &agents[i], &s_goal, &q);
    CriticLoss<double>(plain, i, open, &agents[i], &s_open, &q);
    for (int j = 0; j < 8; ++j) {
      const bool bootstraps = i > 0 && in.success(j) != 0.0;
      const double want = bootstraps ? s_open.target_q(j) : s_plain.target_q(j);
      EXPECT_NEAR(s_goal.target_q(j), want, 1e-12) << "robot " << i << " sample " << j;
      if (in.terminated(j) != 0.0) {  // the two cases differ there, so the test can fail
        EXPECT_GT(std::abs(s_open.target_q(j) - s_plain.target_q(j)), 1e-6);
      }
    }
  }
}

void CheckCriticGradient(bool attention, CriticStyle style = {}) {
  SacOptions o = TinyOptions(attention);
  o.critic_style = style;
  auto agents = MakeAgents(o, 7);
  const SacInputs<double> in = MakeInputs(o, 5, 8);
  SacScratch<double> s;
  double q = 0;
  SacAgent<double>& a = agents[0];
  CriticLoss<double>(o, 0, in, &a, &s, &q);
  const Eigen::VectorXd analytic = a.critic_params.grads();
  const Eigen::VectorXd numeric = NumericGrad(
      [&] { return CriticLoss<double>(o, 0, in, &a, &s, &q); }, &a.critic_params.values());
  EXPECT_LT(MaxRelError(analytic, numeric), 1e-6);
}

TEST(SacCriticLoss, GradientMatchesFiniteDifferencesMlp) { CheckCriticGradient(false); }
TEST(SacCriticLoss, GradientMatchesFiniteDifferencesAttention) { CheckCriticGradient(true); }
TEST(SacCriticLoss, GradientMatchesFiniteDifferencesSeparateTwinsLayerNorm) {
  CheckCriticGradient(false, {.separate_twins = true, .layer_norm = true});
  CheckCriticGradient(true, {.separate_twins = true, .layer_norm = false});
}

// Separate twins are two networks: perturbing Q2's weights moves row 1 only, and each row
// equals a plain MLP recomputation of its own network ("critic.q1.*" / "critic.q2.*").
TEST(SacCritic, SeparateTwinsAreTwoIndependentNetworks) {
  SacOptions o = TinyOptions();
  o.critic_style.separate_twins = true;
  auto agents = MakeAgents(o, 21);
  const SacInputs<double> in = MakeInputs(o, 3, 22);
  CriticCache<double> c;
  SacAgent<double>& a = agents[0];
  const MatD q = a.critic.Forward(a.critic_params, in.obs, in.action, &c);
  ASSERT_EQ(q.rows(), 2);
  const int w2 = a.critic_params.layout().Find("critic.q2.l0.weight");
  ASSERT_GE(w2, 0);
  ASSERT_GE(a.critic_params.layout().Find("critic.q1.l0.weight"), 0);
  a.critic_params.value(w2).array() += 0.5;
  const MatD q_moved = a.critic.Forward(a.critic_params, in.obs, in.action, &c);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(q_moved(0, j), q(0, j));
    EXPECT_GT(std::abs(q_moved(1, j) - q(1, j)), 1e-9);
  }
}

// ------------------------------------------------------------------ actor loss

void CheckActorLoss(bool attention, CriticStyle style = {}) {
  SacOptions o = TinyOptions(attention);
  o.critic_style = style;
  auto agents = MakeAgents(o, 9);
  const SacInputs<double> in = MakeInputs(o, 5, 10);
  Rng rng(11);
  const MatD eps = Random(&rng, kActionDim, 5, -1.5, 1.5);
  SacScratch<double> s;
  SacAgent<double>& a = agents[2];
  a.critic_params.grads().setConstant(7.0);  // must stay untouched (critic frozen)
  const double coef = 0.25;
  double mean_lp = 0;
  const double loss = ActorLoss<double>(2, in, eps, coef, &a, &s, &mean_lp);
  EXPECT_TRUE((a.critic_params.grads().array() == 7.0).all());

  // Hand recomputation: E[coef log pi(a~) - min Q(o, a~^2, a^{0,1})].
  nn::ActorCache<double> cache;
  a.actor.Sample(a.actor_params, in.obs.middleCols(2 * 5, 5), eps, &cache);
  MatD joint = in.action;
  joint.bottomRows(2) = cache.dist.action;
  double want = 0, want_lp = 0;
  for (int j = 0; j < 5; ++j) {
    const auto q = ManualQ(a.critic_params, in.obs, joint, j);
    want += (coef * cache.dist.log_prob(j) - std::min(q[0], q[1])) / 5;
    want_lp += cache.dist.log_prob(j) / 5;
  }
  if (!attention && !style.separate_twins && !style.layer_norm) {
    EXPECT_NEAR(loss, want, 1e-12);  // ManualQ is the plain MLP critic only
  }
  EXPECT_NEAR(mean_lp, want_lp, 1e-12);

  const Eigen::VectorXd analytic = a.actor_params.grads();
  const Eigen::VectorXd numeric = NumericGrad(
      [&] { return ActorLoss<double>(2, in, eps, coef, &a, &s, &mean_lp); },
      &a.actor_params.values());
  EXPECT_LT(MaxRelError(analytic, numeric), 1e-6);
  EXPECT_GT(analytic.norm(), 1e-3);
}

TEST(SacActorLoss, ValueAndFiniteDifferenceGradientMlp) { CheckActorLoss(false); }
TEST(SacActorLoss, FiniteDifferenceGradientAttention) { CheckActorLoss(true); }
TEST(SacActorLoss, FiniteDifferenceGradientSeparateTwinsLayerNorm) {
  CheckActorLoss(false, {.separate_twins = true, .layer_norm = true});
}

// ------------------------------------------------------------------ behaviour cloning

// L_bc recomputed by hand from the trunk, for both objectives: -E[log pi(atanh(clip a_d) |
// o_d)] and E||tanh(mu) - a_d||^2; its gradient (times the scale, added to what the grads
// held) by finite differences.
void CheckCloneLoss(bool attention, CloneObjective objective, bool weighted = false) {
  const SacOptions o = TinyOptions(attention);
  auto agents = MakeAgents(o, 31);
  SacAgent<double>& a = agents[1];
  Rng rng(32);
  const int b = 6;
  const MatD obs = Random(&rng, o.dims.obs_dim, b, -1, 1);
  MatD act = Random(&rng, kActionDim, b, -0.9, 0.9);
  act(0, 0) = 1.0;   // saturated teacher commands are pulled inside the bounds
  act(1, 1) = -1.0;
  SacScratch<double> s;
  const double scale = 0.7;
  a.actor_params.ZeroGrad();
  a.actor_params.grads().array() += 0.25;  // the term adds to what is there
  nn::RowVector<double> weights(1, b);
  weights << 1.0, 0.0, 0.5, 1.0, 0.0, 2.0;
  const nn::RowVector<double>* w = weighted ? &weights : nullptr;
  const double loss = CloneLoss<double>(obs, act, scale, objective, &a, &s, w);

  nn::ActorCache<double> cache;
  const MatD trunk = a.actor.Forward(a.actor_params, obs, &cache);
  double want = 0;
  for (int j = 0; j < b; ++j) {
    for (int i = 0; i < kActionDim; ++i) {
      const double mu = trunk(i, j);
      if (objective == CloneObjective::kSquaredError) {
        want += (weighted ? weights(j) : 1.0) * (std::tanh(mu) - act(i, j)) *
                (std::tanh(mu) - act(i, j)) / b;
        continue;
      }
      const double target = std::clamp(act(i, j), -kCloneActionBound, kCloneActionBound);
      const double u = std::atanh(target);
      const double log_std = std::clamp(trunk(kActionDim + i, j), -20.0, 2.0);
      const double z = (u - mu) / std::exp(log_std);
      const double log_p = -0.5 * z * z - log_std - 0.5 * std::log(2 * M_PI) -
                           std::log(1 - std::tanh(u) * std::tanh(u));
      want -= log_p / b;
    }
  }
  EXPECT_NEAR(loss, want, 1e-9);

  const Eigen::VectorXd analytic = (a.actor_params.grads().array() - 0.25).matrix();
  const Eigen::VectorXd numeric = NumericGrad(
      [&] { return scale * CloneLoss<double>(obs, act, scale, objective, &a, &s, w); },
      &a.actor_params.values());
  EXPECT_LT(MaxRelError(analytic, numeric), 1e-6);
  EXPECT_GT(analytic.norm(), 1e-3);
}

TEST(SacCloneLoss, ValueAndFiniteDifferenceGradientMlp) {
  CheckCloneLoss(false, CloneObjective::kLikelihood);
}
TEST(SacCloneLoss, FiniteDifferenceGradientAttention) {
  CheckCloneLoss(true, CloneObjective::kLikelihood);
}
TEST(SacCloneLoss, SquaredErrorValueAndFiniteDifferenceGradientMlp) {
  CheckCloneLoss(false, CloneObjective::kSquaredError);
}
TEST(SacCloneLoss, SquaredErrorFiniteDifferenceGradientAttention) {
  CheckCloneLoss(true, CloneObjective::kSquaredError);
}
TEST(SacCloneLoss, WeightedSquaredErrorValueAndFiniteDifferenceGradient) {
  CheckCloneLoss(false, CloneObjective::kSquaredError, /*weighted=*/true);
  CheckCloneLoss(true, CloneObjective::kSquaredError, /*weighted=*/true);
}

// The residual anchor's Q-filter: weight 1 exactly where the critic values the anchor
// action (a zero correction) at least as much as the actor's sample, min Q recomputed by
// hand; the critic is not touched; both outcomes occur on this batch.
TEST(SacQFilter, AnchorsWhereTheCriticPrefersTheAnchorAction) {
  const SacOptions o = TinyOptions(false);
  auto agents = MakeAgents(o, 41);
  const int b = 40;
  const SacInputs<double> in = MakeInputs(o, b, 42);
  Rng rng(43);
  const MatD eps = Random(&rng, kActionDim, b, -1.5, 1.5);
  SacScratch<double> s;
  SacAgent<double>& a = agents[1];
  double mean_lp = 0;
  ActorLoss<double>(1, in, eps, 0.1, &a, &s, &mean_lp);
  const nn::RowVector<double> min_q_pi = s.min_q;
  a.critic_params.grads().setConstant(3.0);
  const MatD zero = MatD::Zero(kActionDim, b);
  const double share = QFilterWeights<double>(1, in, zero, &a, &s);
  EXPECT_TRUE((a.critic_params.grads().array() == 3.0).all());
  MatD joint = in.action;
  joint.middleRows(kActionDim, kActionDim).setZero();
  int anchored = 0;
  for (int j = 0; j < b; ++j) {
    const auto q = ManualQ(a.critic_params, in.obs, joint, j);
    const bool prefer_anchor = std::min(q[0], q[1]) >= min_q_pi(j);
    EXPECT_EQ(s.anchor_weights(j), prefer_anchor ? 1.0 : 0.0) << "sample " << j;
    anchored += prefer_anchor;
  }
  EXPECT_NEAR(share, static_cast<double>(anchored) / b, 1e-12);
  EXPECT_GT(anchored, 0);
  EXPECT_LT(anchored, b);
}

// Clone() steps only the actors toward the teacher: on a fixed pair set the loss falls, and
// critics, temperatures and the update count do not move.
TEST(MultiRobotSac, CloneLearnsTheTeacherAndTouchesNothingElse) {
  SacOptions o = TinyOptions();
  o.actor_hidden = {32, 32};
  MultiRobotSac sac(o);
  Rng rng(41);
  DemoBatch demo;
  for (int r = 0; r < kRobots; ++r) {
    demo.obs[r] = Random(&rng, o.dims.obs_dim, 64, -1, 1).cast<float>();
    // A smooth teacher: a = 0.8 tanh(W o), different per robot.
    const MatD w = Random(&rng, kActionDim, o.dims.obs_dim, -1, 1);
    demo.action[r] = (0.8 * (w * demo.obs[r].cast<double>()).array().tanh()).matrix().cast<float>();
  }
  const nn::Vector<float> critic0 = sac.agent(1).critic_params.values();
  const float log_alpha0 = sac.agent(1).log_alpha.values()(0);
  const std::array<double, kRobots> first = sac.Clone(demo, 1e-2);
  std::array<double, kRobots> last{};
  for (int k = 0; k < 300; ++k) last = sac.Clone(demo, 1e-2);
  for (int r = 0; r < kRobots; ++r) EXPECT_LT(last[r], first[r] - 1.0) << "robot " << r;
  EXPECT_EQ(sac.agent(1).critic_params.values(), critic0);
  EXPECT_EQ(sac.agent(1).log_alpha.values()(0), log_alpha0);
  EXPECT_EQ(sac.updates(), 0);
}

// ------------------------------------------------------------------ temperature

TEST(SacTemperature, MovesAlphaTowardTheTargetEntropy) {
  const SacOptions o = TinyOptions();
  for (const double mean_log_prob : {5.0, -5.0}) {
    auto agents = MakeAgents(o, 12);
    SacAgent<double>& a = agents[0];
    const double before = a.alpha();
    const double loss = TemperatureLoss<double>(-2.0, mean_log_prob, &a);
    EXPECT_NEAR(loss, -std::log(0.3) * (mean_log_prob - 2.0), 1e-12);
    a.alpha_adam.Step(&a.log_alpha, 0.01);
    // E[log pi] = 5 > -H = 2: entropy below target -> alpha up; E[log pi] = -5 -> alpha down.
    if (mean_log_prob > 2.0) {
      EXPECT_GT(a.alpha(), before);
    } else {
      EXPECT_LT(a.alpha(), before);
    }
  }
}


// ------------------------------------------------------------------ MultiRobotSac (float)

Batch MakeBatch(const SacOptions& o, int b, uint64_t seed) {
  const SacInputs<double> in = MakeInputs(o, b, seed);
  Batch batch;
  for (int k = 0; k < kRobots; ++k) {
    batch.obs[k] = in.obs.middleCols(k * b, b).cast<float>();
    batch.next_obs[k] = in.next_obs.middleCols(k * b, b).cast<float>();
  }
  batch.joint = nn::Matrix<float>::Zero(1, b);
  batch.next_joint = batch.joint;
  batch.action = in.action.cast<float>();
  batch.log_prob = nn::Matrix<float>::Zero(kRobots, b);
  batch.reward = in.reward.cast<float>();
  batch.r_int = in.r_int.cast<float>();
  batch.terminated = in.terminated.cast<float>();
  batch.success = in.success.cast<float>();
  batch.truncated = (1.0 - in.terminated.array()).matrix().cast<float>();
  return batch;
}

// A replay record keeps every field of a step, the episode-end flags included, and a
// gathered batch puts them in the rows the losses read.
TEST(Batch, RecordRoundTripAndGatherKeepTheEndFlags) {
  const RecordLayout l(Dims{.obs_dim = 3, .joint_dim = 2});
  Step s;
  s.obs = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  s.next_obs = {9, 8, 7, 6, 5, 4, 3, 2, 1};
  s.joint = {0.5f, -0.5f};
  s.next_joint = {1.5f, -1.5f};
  s.action = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};
  s.log_prob = {-1, -2, -3};
  s.reward = {4, 5, 6};
  s.r_int = 0.25f;
  for (const auto& [terminated, success, truncated] :
       {std::tuple{true, true, false}, std::tuple{true, false, false},
        std::tuple{false, false, true}}) {
    s.terminated = terminated;
    s.success = success;
    s.truncated = truncated;
    std::vector<float> rec(static_cast<size_t>(l.size));
    PackStep(l, s, rec);
    Step back;
    UnpackStep(l, rec, &back);
    EXPECT_EQ(back.obs, s.obs);
    EXPECT_EQ(back.next_obs, s.next_obs);
    EXPECT_EQ(back.joint, s.joint);
    EXPECT_EQ(back.next_joint, s.next_joint);
    EXPECT_EQ(back.action, s.action);
    EXPECT_EQ(back.log_prob, s.log_prob);
    EXPECT_EQ(back.reward, s.reward);
    EXPECT_EQ(back.r_int, s.r_int);
    EXPECT_EQ(back.terminated, terminated);
    EXPECT_EQ(back.success, success);
    EXPECT_EQ(back.truncated, truncated);
    const std::span<const float> view(rec);
    Batch b;
    GatherBatch(l, std::span<const std::span<const float>>(&view, 1), &b);
    EXPECT_EQ(b.terminated(0, 0), terminated ? 1.0f : 0.0f);
    EXPECT_EQ(b.success(0, 0), success ? 1.0f : 0.0f);
    EXPECT_EQ(b.truncated(0, 0), truncated ? 1.0f : 0.0f);
    EXPECT_EQ(b.reward(2, 0), 6.0f);
  }
}

TEST(MultiRobotSac, PolyakTargetUpdate) {
  SacOptions o = TinyOptions();
  o.tau = 0.1;
  MultiRobotSac sac(o);
  const Batch batch = MakeBatch(o, 8, 20);
  std::array<Eigen::VectorXf, kRobots> old_target;
  for (int i = 0; i < kRobots; ++i) old_target[i] = sac.agent(i).target_params.values();
  sac.Update(batch, 1e-2, 0.0);
  for (int i = 0; i < kRobots; ++i) {
    const Eigen::VectorXf& online = sac.agent(i).critic_params.values();
    const Eigen::VectorXf want = 0.1f * online + 0.9f * old_target[i];
    EXPECT_LT((sac.agent(i).target_params.values() - want).cwiseAbs().maxCoeff(), 1e-6f);
    EXPECT_GT((online - old_target[i]).norm(), 1e-4f);  // the critic did move
  }
}

TEST(MultiRobotSac, EntropyInRewardUsesBetaAndFreezesAlpha) {
  SacOptions o = TinyOptions();
  o.entropy_in_reward = true;
  MultiRobotSac sac(o);
  const Batch batch = MakeBatch(o, 8, 21);
  const auto stats = sac.Update(batch, 1e-2, 0.125);
  for (int i = 0; i < kRobots; ++i) {
    EXPECT_EQ(stats[i].alpha, 0.125);
    EXPECT_EQ(stats[i].alpha_loss, 0.0);
    EXPECT_FLOAT_EQ(sac.agent(i).alpha(), 0.3f);
  }
  SacOptions o2 = TinyOptions();
  MultiRobotSac sac2(o2);
  const auto stats2 = sac2.Update(batch, 1e-2, 0.125);
  for (int i = 0; i < kRobots; ++i) {
    EXPECT_NEAR(stats2[i].alpha, 0.3, 1e-6);  // SAC: alpha_i, beta ignored
    EXPECT_NE(sac2.agent(i).alpha(), 0.3f);   // and the temperature stepped
  }
}

TEST(MultiRobotSac, SameSeedSameParameters) {
  const SacOptions o = TinyOptions();
  SacOptions other = o;
  other.seed = 99;
  MultiRobotSac a(o), b(o), c(other);
  for (int n = 0; n < 5; ++n) {
    const Batch batch = MakeBatch(o, 16, 30 + n);
    a.Update(batch, 3e-3, 0.0);
    b.Update(batch, 3e-3, 0.0);
    c.Update(batch, 3e-3, 0.0);
  }
  for (int i = 0; i < kRobots; ++i) {
    EXPECT_TRUE(a.agent(i).actor_params.values() == b.agent(i).actor_params.values());
    EXPECT_TRUE(a.agent(i).critic_params.values() == b.agent(i).critic_params.values());
    EXPECT_TRUE(a.agent(i).target_params.values() == b.agent(i).target_params.values());
    EXPECT_EQ(a.agent(i).alpha(), b.agent(i).alpha());
    EXPECT_FALSE(a.agent(i).actor_params.values() == c.agent(i).actor_params.values());
  }
}

// A frozen-actor update (critic warm-up after cloning) steps the critics and their targets
// only: actors and temperatures stay bit for bit.
TEST(MultiRobotSac, FrozenActorUpdateStepsOnlyTheCritics) {
  MultiRobotSac sac(TinyOptions());
  std::array<Eigen::VectorXf, kRobots> actor, critic, target;
  std::array<float, kRobots> alpha{};
  for (int i = 0; i < kRobots; ++i) {
    actor[i] = sac.agent(i).actor_params.values();
    critic[i] = sac.agent(i).critic_params.values();
    target[i] = sac.agent(i).target_params.values();
    alpha[i] = sac.agent(i).alpha();
  }
  CloneTerm frozen;
  frozen.actor_frozen = true;
  sac.Update(MakeBatch(TinyOptions(), 16, 41), 3e-3, 0.0, frozen);
  for (int i = 0; i < kRobots; ++i) {
    EXPECT_TRUE(sac.agent(i).actor_params.values() == actor[i]) << i;
    EXPECT_EQ(sac.agent(i).alpha(), alpha[i]) << i;
    EXPECT_FALSE(sac.agent(i).critic_params.values() == critic[i]) << i;
    EXPECT_FALSE(sac.agent(i).target_params.values() == target[i]) << i;
  }
  sac.Update(MakeBatch(TinyOptions(), 16, 42), 3e-3, 0.0);
  for (int i = 0; i < kRobots; ++i) {
    EXPECT_FALSE(sac.agent(i).actor_params.values() == actor[i]) << i;
  }
}

// CheckFinite names the robot and network that holds the first NaN or infinity.
TEST(MultiRobotSac, CheckFiniteNamesTheDivergedNetwork) {
  MultiRobotSac sac(TinyOptions());
  sac.Update(MakeBatch(TinyOptions(), 16, 40), 3e-3, 0.0);
  EXPECT_TRUE(sac.CheckFinite().ok());
  sac.agent(2).critic_params.values()(3) = std::numeric_limits<float>::infinity();
  const Status st = sac.CheckFinite();
  EXPECT_EQ(st.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("robot 2's critic"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("after update 1"), std::string::npos) << st.message();
  sac.agent(2).critic_params.values()(3) = 0.0f;
  sac.agent(1).actor_params.values()(0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(sac.CheckFinite().message().find("robot 1's actor"), std::string::npos);
}

TEST(MultiRobotSac, VisitStateSeesEveryBufferOnce) {
  MultiRobotSac sac(TinyOptions());
  int with_adam = 0, without = 0;
  int64_t floats = 0;
  sac.VisitState([&](const std::string& name, nn::ParamBuffer<float>* p, nn::Adam<float>* adam) {
    EXPECT_EQ(name.rfind("robot", 0), 0u) << name;
    floats += p->size();
    if (adam != nullptr) {
      ++with_adam;
      EXPECT_EQ(adam->m().size(), p->size()) << name;
    } else {
      ++without;
    }
  });
  EXPECT_EQ(with_adam, 3 * kRobots);  // actor, critic, log_alpha
  EXPECT_EQ(without, kRobots);        // target critics
  int64_t want = 0;
  for (int i = 0; i < kRobots; ++i) {
    const SacAgent<float>& a = sac.agent(i);
    want += a.actor_params.size() + 2 * a.critic_params.size() + 1;
  }
  EXPECT_EQ(floats, want);
}

// One-step bandit: r^i = -||a^i - a*||^2, every transition terminal. After a few hundred
// updates the deterministic action of every robot (via nn::Policy, i.e. the exported
// weights) is near a*.
TEST(MultiRobotSac, LearnsOneStepBandit) {
  SacOptions o;
  o.dims.obs_dim = 4;
  o.actor_hidden = {64, 64};
  o.critic_hidden = {64, 64};
  o.initial_alpha = 0.01;
  o.intrinsic_coef = 0.0;
  o.seed = 3;
  MultiRobotSac sac(o);
  const float target[2] = {0.5f, -0.3f};
  Rng rng(4);
  const int b = 128;
  Batch batch = MakeBatch(o, b, 40);
  batch.terminated.setOnes();
  for (int n = 0; n < 800; ++n) {
    for (int j = 0; j < b; ++j) {
      for (int r = 0; r < kJointAction; ++r) batch.action(r, j) = rng.Uniform(-1, 1);
      for (int k = 0; k < kRobots; ++k) {
        const float dx = batch.action(2 * k, j) - target[0];
        const float dy = batch.action(2 * k + 1, j) - target[1];
        batch.reward(k, j) = -(dx * dx + dy * dy);
      }
    }
    sac.Update(batch, n < 600 ? 3e-3 : 1e-3, 0.0);
  }
  const std::vector<float> obs(batch.obs[0].col(0).data(), batch.obs[0].col(0).data() + 4);
  for (int i = 0; i < kRobots; ++i) {
    nn::Policy policy(sac.actor_config(), 123);
    const nn::ParamBuffer<float>& p = sac.agent(i).actor_params;
    ASSERT_TRUE(policy.LoadValues({p.values().data(), static_cast<size_t>(p.size())},
                                  p.fingerprint()).ok());
    float action[2], log_prob = 0;
    policy.Act(obs, nullptr, true, action, &log_prob);
    EXPECT_NEAR(action[0], target[0], 0.15) << "robot " << i;
    EXPECT_NEAR(action[1], target[1], 0.15) << "robot " << i;
  }
}

}  // namespace
}  // namespace cemrrl::learner
