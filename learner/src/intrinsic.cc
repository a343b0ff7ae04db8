#include "cemrrl/learner/intrinsic.h"

#include <algorithm>
#include <cmath>

#include "cemrrl/base/check.h"
#include "cemrrl/nn/loss.h"

namespace cemrrl::learner {
namespace {

constexpr int kEmbedDim = 16;

nn::MlpConfig Net(std::vector<int> sizes, bool paper) {
  nn::MlpConfig c;
  c.sizes = std::move(sizes);
  c.activation = paper ? nn::Activation::kLeakyRelu : nn::Activation::kRelu;
  c.layer_norm = paper;
  return c;
}

void InitNet(const IntrinsicOptions& o, const nn::Mlp<float>& net, nn::ParamBuffer<float>* p,
             Rng* rng) {
  if (o.orthogonal_init) {
    net.InitOrthogonal(p, rng, std::sqrt(2.0), 1.0);
  } else {
    net.InitDefault(p, rng);
  }
}

}  // namespace

IntrinsicOptions PaperIntrinsicOptions(int joint_dim) {
  IntrinsicOptions o;
  o.joint_dim = joint_dim;
  o.rnd = Net({joint_dim, 128, kEmbedDim}, true);
  o.embed = Net({joint_dim, 128, 128, 128, kEmbedDim}, true);
  o.inverse = Net({2 * kEmbedDim, 128, 128, 128, kJointAction}, true);
  return o;
}

IntrinsicOptions ReferenceIntrinsicOptions(int joint_dim) {
  IntrinsicOptions o;
  o.joint_dim = joint_dim;
  o.rnd = Net({joint_dim, 128, 128, 128, 128, kEmbedDim}, false);
  o.embed = Net({joint_dim, 128, 128, kEmbedDim}, false);
  o.inverse = Net({2 * kEmbedDim, 128, 128, kJointAction}, false);
  o.orthogonal_init = true;
  o.rnd_mse_loss = true;
  return o;
}

// eq. (Novelty): N_d(t) = max(N_s(o_{t+1}) - alpha N_s(o_t), 0).
double NoveltyDifference(double ns_t, double ns_next, double alpha) {
  return std::max(ns_next - alpha * ns_t, 0.0);
}

// eq. (inr): r = sqrt(2 b_s) N_d + c_s; a dropped state term leaves the other alone.
double CombineIntrinsic(const IntrinsicTermsOn& on, double novelty, double bonus,
                        double entropy) {
  CEMRRL_CHECK(on.novelty || on.bonus);
  double state_term = 1.0;
  if (on.bonus) state_term *= std::sqrt(2.0 * std::max(bonus, 0.0));
  if (on.novelty) state_term *= novelty;
  return state_term + (on.entropy ? entropy : 0.0);
}

EpisodicBonus::EpisodicBonus(int dim, double lambda)
    : lambda_(lambda), c_(dim, dim), h_(dim), u_(dim) {
  CEMRRL_CHECK(lambda > 0.0);
  Reset();
}

void EpisodicBonus::Reset() { c_ = Eigen::MatrixXd::Identity(c_.rows(), c_.cols()) / lambda_; }

double EpisodicBonus::ScoreAndAdd(std::span<const float> h) {
  CEMRRL_CHECK(static_cast<int>(h.size()) == h_.size());
  for (int i = 0; i < h_.size(); ++i) h_[i] = h[i];
  // eq. (bonus): b = h^T C h, with C the inverse over the steps before this one.
  u_.noalias() = c_ * h_;
  const double b = h_.dot(u_);
  // Sherman–Morrison: (A + h h^T)^-1 = C - (C h)(C h)^T / (1 + h^T C h).
  c_.noalias() -= (u_ * u_.transpose()) / (1.0 + b);
  return b;
}

IntrinsicReward::IntrinsicReward(const IntrinsicOptions& o)
    : options_(o), bonus_(o.embed.sizes.back(), o.lambda) {
  CEMRRL_CHECK(o.rnd.sizes.front() == o.joint_dim && o.embed.sizes.front() == o.joint_dim);
  CEMRRL_CHECK(o.inverse.sizes.front() == 2 * o.embed.sizes.back());
  CEMRRL_CHECK(o.inverse.sizes.back() == o.action_dim);
  nn::ParamLayout lf, lfhat, lh, lg;
  f_net_ = nn::Mlp<float>(&lf, "rnd_target", o.rnd);
  fhat_net_ = nn::Mlp<float>(&lfhat, "rnd_predictor", o.rnd);
  h_net_ = nn::Mlp<float>(&lh, "embedding", o.embed);
  g_net_ = nn::Mlp<float>(&lg, "inverse_dynamics", o.inverse);
  f_ = nn::ParamBuffer<float>(lf);
  fhat_ = nn::ParamBuffer<float>(lfhat);
  h_ = nn::ParamBuffer<float>(lh);
  g_ = nn::ParamBuffer<float>(lg);
  Rng rng(o.seed);
  InitNet(o, f_net_, &f_, &rng);
  InitNet(o, fhat_net_, &fhat_, &rng);
  InitNet(o, h_net_, &h_, &rng);
  InitNet(o, g_net_, &g_, &rng);
  fhat_adam_ = nn::Adam<float>(fhat_.size());
  h_adam_ = nn::Adam<float>(h_.size());
  g_adam_ = nn::Adam<float>(g_.size());
  beta_adam_ = nn::Adam<float>(1);
  log_beta_ = nn::Vector<float>::Constant(1, static_cast<float>(std::log(o.beta_init)));
  log_beta_grad_ = nn::Vector<float>::Zero(1);
  pair_.resize(o.joint_dim, 2);
}

double IntrinsicReward::beta() const { return std::exp(static_cast<double>(log_beta_[0])); }

void IntrinsicReward::BeginEpisode() { bonus_.Reset(); }

// N_s per column of x into *out_norms; returns the mean.
double IntrinsicReward::Novelty(const nn::Matrix<float>& x, nn::Matrix<float>* out_norms) {
  const nn::Matrix<float>& target = f_net_.Forward(f_, x, &f_cache_);
  const nn::Matrix<float>& pred = fhat_net_.Forward(fhat_, x, &fhat_cache_);
  out_norms->resize(1, x.cols());
  for (int c = 0; c < x.cols(); ++c) (*out_norms)(0, c) = (pred.col(c) - target.col(c)).norm();
  return out_norms->mean();
}

IntrinsicTerms IntrinsicReward::Score(std::span<const float> joint,
                                      std::span<const float> next_joint,
                                      double joint_log_prob) {
  const int jd = options_.joint_dim;
  CEMRRL_CHECK(static_cast<int>(joint.size()) == jd && static_cast<int>(next_joint.size()) == jd);
  std::copy(joint.begin(), joint.end(), pair_.col(0).data());
  std::copy(next_joint.begin(), next_joint.end(), pair_.col(1).data());
  IntrinsicTerms t;
  Novelty(pair_, &grad_);
  t.ns_t = grad_(0, 0);
  t.ns_next = grad_(0, 1);
  t.novelty = NoveltyDifference(t.ns_t, t.ns_next, options_.alpha);
  const nn::Matrix<float>& h = h_net_.Forward(h_, pair_.col(0), &h_cache_);
  t.bonus = bonus_.ScoreAndAdd({h.data(), static_cast<size_t>(h.rows())});
  // eq. (entropy): c_s = -beta log pi(a_t | o_t).
  t.entropy = -beta() * joint_log_prob;
  t.r_int = CombineIntrinsic(options_.terms, t.novelty, t.bonus, t.entropy);
  return t;
}

// L_f = E[N_s] (paper) or MSE (reference) on the batch's o_t; updates f^ only.
double IntrinsicReward::UpdateRnd(const Batch& batch, double lr) {
  const nn::Matrix<float>& target = f_net_.Forward(f_, batch.joint, &f_cache_);
  const nn::Matrix<float>& pred = fhat_net_.Forward(fhat_, batch.joint, &fhat_cache_);
  const float rnd_loss = options_.rnd_mse_loss ? nn::MseLoss<float>(pred, target, &grad_)
                                               : nn::L2NormLoss<float>(pred, target, &grad_);
  fhat_.ZeroGrad();
  fhat_net_.Backward(&fhat_, &fhat_cache_, grad_, nullptr, nn::GradMode::kParamsOnly);
  fhat_adam_.Step(&fhat_, lr);
  return rnd_loss;
}

// eq. (lg): L_g = E || g(h(o_t), h(o_{t+1})) - a_t ||^2 on real tuples; updates h and g.
double IntrinsicReward::UpdateInverse(const Batch& batch, double lr) {
  const int e = options_.embed.sizes.back();
  const nn::Matrix<float>& h_t = h_net_.Forward(h_, batch.joint, &h_cache_);
  const nn::Matrix<float>& h_next = h_net_.Forward(h_, batch.next_joint, &h_next_cache_);
  d_h_.resize(2 * e, batch.size());
  d_h_.topRows(e) = h_t;
  d_h_.bottomRows(e) = h_next;
  const nn::Matrix<float>& a_pred = g_net_.Forward(g_, d_h_, &g_cache_);
  const float inverse_loss = nn::SquaredErrorLoss<float>(a_pred, batch.action, &grad_);
  g_.ZeroGrad();
  h_.ZeroGrad();
  g_net_.Backward(&g_, &g_cache_, grad_, &d_g_in_);
  h_net_.Backward(&h_, &h_cache_, d_g_in_.topRows(e), nullptr, nn::GradMode::kParamsOnly);
  h_net_.Backward(&h_, &h_next_cache_, d_g_in_.bottomRows(e), nullptr,
                  nn::GradMode::kParamsOnly);
  g_adam_.Step(&g_, lr);
  h_adam_.Step(&h_, lr);
  return inverse_loss;
}

// eq. (beta): L_beta = -beta E[log pi_joint + H_joint], parameterised by log beta.
double IntrinsicReward::UpdateBeta(const Batch& batch, double lr) {
  const double mean_log_pi = batch.log_prob.colwise().sum().mean();
  const double entropy_gap = mean_log_pi + options_.target_joint_entropy;
  const double beta_loss = -static_cast<double>(log_beta_[0]) * entropy_gap;
  log_beta_grad_[0] = static_cast<float>(-entropy_gap);
  beta_adam_.Step(log_beta_, log_beta_grad_, lr);
  return beta_loss;
}

IntrinsicStats IntrinsicReward::Update(const Batch& batch, double lr, bool episode_end) {
  IntrinsicStats s;
  s.rnd_loss = UpdateRnd(batch, lr);
  s.inverse_loss = UpdateInverse(batch, lr);
  if (!options_.beta_per_episode || episode_end) s.beta_loss = UpdateBeta(batch, lr);
  s.beta = beta();
  return s;
}

void IntrinsicReward::VisitState(const Visitor& visit) {
  visit("rnd_target", &f_, nullptr);
  visit("rnd_predictor", &fhat_, &fhat_adam_);
  visit("embedding", &h_, &h_adam_);
  visit("inverse_dynamics", &g_, &g_adam_);
}

}  // namespace cemrrl::learner
