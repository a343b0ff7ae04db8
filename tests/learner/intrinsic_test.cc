#include "cemrrl/learner/intrinsic.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <vector>

namespace cemrrl::learner {
namespace {

std::vector<float> RandomVec(int n, Rng* rng) {
  std::vector<float> v(n);
  for (float& x : v) x = static_cast<float>(rng->Normal());
  return v;
}

TEST(NoveltyDifference, ClipsAtZeroAndScalesByAlpha) {
  EXPECT_DOUBLE_EQ(NoveltyDifference(1.0, 2.0, 0.5), 1.5);   // 2 - 0.5*1
  EXPECT_DOUBLE_EQ(NoveltyDifference(4.0, 1.0, 0.5), 0.0);   // 1 - 2 < 0
  EXPECT_DOUBLE_EQ(NoveltyDifference(2.0, 3.0, 1.0), 1.0);
}

TEST(CombineIntrinsic, EachAblationDropsItsTerm) {
  const double nd = 0.3, b = 0.08, cs = 0.05;  // sqrt(2*0.08) = 0.4
  EXPECT_NEAR(CombineIntrinsic({true, true, true}, nd, b, cs), 0.4 * 0.3 + 0.05, 1e-12);
  EXPECT_NEAR(CombineIntrinsic({false, true, true}, nd, b, cs), 0.4 + 0.05, 1e-12);   // EB-PE
  EXPECT_NEAR(CombineIntrinsic({true, false, true}, nd, b, cs), 0.3 + 0.05, 1e-12);   // NF-PE
  EXPECT_NEAR(CombineIntrinsic({true, true, false}, nd, b, cs), 0.4 * 0.3, 1e-12);    // NF-EB
}

TEST(EpisodicBonus, ShermanMorrisonMatchesDirectInverseAndResets) {
  const int dim = 16;
  const double lambda = 0.1;
  EpisodicBonus bonus(dim, lambda);
  Rng rng(3);
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(dim, dim);
  std::vector<float> first;
  for (int t = 0; t < 40; ++t) {
    std::vector<float> h = RandomVec(dim, &rng);
    if (t == 0) first = h;
    Eigen::VectorXd hd = Eigen::Map<Eigen::VectorXf>(h.data(), dim).cast<double>();
    const Eigen::MatrixXd c = (sum + lambda * Eigen::MatrixXd::Identity(dim, dim)).inverse();
    const double direct = hd.dot(c * hd);
    EXPECT_NEAR(bonus.ScoreAndAdd(h), direct, 1e-8 * std::max(1.0, direct)) << "step " << t;
    sum += hd * hd.transpose();
  }
  // First step of an episode: C = I / lambda, so b = |h|^2 / lambda.
  bonus.Reset();
  Eigen::VectorXd h0 = Eigen::Map<Eigen::VectorXf>(first.data(), dim).cast<double>();
  EXPECT_NEAR(bonus.ScoreAndAdd(first), h0.squaredNorm() / lambda, 1e-9 * h0.squaredNorm());
  // Seeing the same embedding again lowers its bonus.
  EXPECT_LT(bonus.ScoreAndAdd(first), h0.squaredNorm() / lambda * 0.01);
}

Batch MakeBatch(int joint_dim, int n, Rng* rng, float log_prob) {
  Batch b;
  b.joint = nn::Matrix<float>::Random(joint_dim, n);
  b.next_joint = b.joint + 0.1f * nn::Matrix<float>::Random(joint_dim, n);
  b.action = nn::Matrix<float>::Random(kJointAction, n);
  // Actions a deterministic function of the change, so g can learn them.
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < kJointAction; ++r)
      b.action(r, c) = std::tanh(10.0f * (b.next_joint(r, c) - b.joint(r, c)));
  b.log_prob = nn::Matrix<float>::Constant(kRobots, n, log_prob);
  (void)rng;
  return b;
}

TEST(IntrinsicReward, ScoreCombinesTermsAndEpisodeStartResetsBonus) {
  IntrinsicOptions o = PaperIntrinsicOptions(12);
  IntrinsicReward ir(o);
  Rng rng(5);
  std::vector<float> o0 = RandomVec(12, &rng), o1 = RandomVec(12, &rng);
  ir.BeginEpisode();
  const IntrinsicTerms a = ir.Score(o0, o1, -3.0);
  EXPECT_NEAR(a.novelty, std::max(a.ns_next - 0.5 * a.ns_t, 0.0), 1e-9);
  EXPECT_NEAR(a.entropy, 0.01 * 3.0, 1e-6);  // -beta log pi with beta_init 0.01
  EXPECT_NEAR(a.r_int, std::sqrt(2 * a.bonus) * a.novelty + a.entropy, 1e-9);
  const IntrinsicTerms again = ir.Score(o0, o1, -3.0);
  EXPECT_LT(again.bonus, a.bonus);  // o0 seen in this episode
  ir.BeginEpisode();
  EXPECT_NEAR(ir.Score(o0, o1, -3.0).bonus, a.bonus, 1e-6 * a.bonus);
}

TEST(IntrinsicReward, BetaMovesTowardTheEntropyTarget) {
  IntrinsicOptions o = PaperIntrinsicOptions(8);
  Rng rng(1);
  {
    IntrinsicReward ir(o);
    // log pi joint = 3 * 1 = 3 > -H = 6? entropy -3 < target -(-6)... log pi + H_bar = 3 - 6 < 0:
    // the policy is more random than the target (log pi too low) -> beta decreases.
    Batch b = MakeBatch(8, 32, &rng, 1.0f);
    const double before = ir.beta();
    for (int i = 0; i < 20; ++i) ir.Update(b, 1e-2);
    EXPECT_LT(ir.beta(), before);
  }
  {
    IntrinsicReward ir(o);
    Batch b = MakeBatch(8, 32, &rng, 4.0f);  // joint log pi 12 > 6: too deterministic
    const double before = ir.beta();
    for (int i = 0; i < 20; ++i) ir.Update(b, 1e-2);
    EXPECT_GT(ir.beta(), before);
  }
}

TEST(IntrinsicReward, BetaPerEpisodeMovesOnlyAtEpisodeEnds) {
  IntrinsicOptions o = PaperIntrinsicOptions(8);
  o.beta_per_episode = true;
  IntrinsicReward ir(o);
  Rng rng(3);
  Batch b = MakeBatch(8, 32, &rng, 4.0f);  // too deterministic: beta would rise
  const double before = ir.beta();
  for (int i = 0; i < 20; ++i) ir.Update(b, 1e-2, /*episode_end=*/false);
  EXPECT_EQ(ir.beta(), before);
  ir.Update(b, 1e-2, /*episode_end=*/true);
  EXPECT_GT(ir.beta(), before);
}

TEST(IntrinsicReward, UpdatesLowerRndAndInverseLosses) {
  for (const IntrinsicOptions& o : {PaperIntrinsicOptions(10), ReferenceIntrinsicOptions(10)}) {
    IntrinsicReward ir(o);
    Rng rng(2);
    Batch b = MakeBatch(10, 64, &rng, -2.0f);
    const IntrinsicStats first = ir.Update(b, 1e-3);
    IntrinsicStats last;
    for (int i = 0; i < 300; ++i) last = ir.Update(b, 1e-3);
    EXPECT_LT(last.rnd_loss, 0.5 * first.rnd_loss);
    EXPECT_LT(last.inverse_loss, 0.7 * first.inverse_loss);
  }
}

TEST(IntrinsicReward, SameSeedSameScores) {
  IntrinsicOptions o = PaperIntrinsicOptions(6);
  IntrinsicReward a(o), b(o);
  o.seed = 99;
  IntrinsicReward c(o);
  std::vector<float> x(6, 0.5f), y(6, -0.25f);
  a.BeginEpisode();
  b.BeginEpisode();
  c.BeginEpisode();
  const double ra = a.Score(x, y, -1).r_int;
  EXPECT_EQ(ra, b.Score(x, y, -1).r_int);
  EXPECT_NE(ra, c.Score(x, y, -1).r_int);
}

}  // namespace
}  // namespace cemrrl::learner
