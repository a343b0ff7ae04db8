// CEMRRL's self-learning intrinsic reward (paper eqs. Novelty, bonus, entropy, inr; docs/behaviour.md §5.3):
//   N_s(o)  = ||f^(o) - f(o)||_2                 (RND: f frozen, f^ trained)
//   N_d(t)  = max(N_s(o_{t+1}) - alpha N_s(o_t), 0)
//   b_s(t)  = h(o_t)^T C_t h(o_t),  C_t = (sum_{k<t} h(o_k) h(o_k)^T + lambda I)^-1, per episode
//   c_s(t)  = -beta log pi(a_t | o_t)            (joint log-prob of the behaviour policy)
//   r_int   = sqrt(2 b_s) N_d + c_s
// h is trained with an inverse-dynamics model g on real (o_t, a_t, o_{t+1}) tuples.
// Scoring is streaming, in step order, per episode; updates are the fast timescale.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/nn/adam.h"
#include "cemrrl/nn/mlp.h"

namespace cemrrl::learner {

// Which terms of r_int are on (the ablations of docs/behaviour.md §5.6).
struct IntrinsicTermsOn {
  bool novelty = true;  // N_d   (EB-PE drops it)
  bool bonus = true;    // b_s   (NF-PE drops it)
  bool entropy = true;  // c_s   (NF-EB drops it; the temperature returns to the SAC losses)
};

struct IntrinsicOptions {
  int joint_dim = 0;
  int action_dim = kJointAction;
  nn::MlpConfig rnd;      // f and f^ (same architecture), {joint_dim, ..., 16}
  nn::MlpConfig embed;    // h, {joint_dim, ..., 16}
  nn::MlpConfig inverse;  // g, {2 * 16, ..., action_dim}
  bool orthogonal_init = false;  // reference profile
  bool rnd_mse_loss = false;     // reference: L_f = MSE; paper: L_f = E[N_s]
  double alpha = 0.5;            // novelty scale
  double lambda = 0.1;           // episodic matrix regulariser
  double beta_init = 0.01;
  double target_joint_entropy = -6.0;
  // The paper (docs/behaviour.md §5.3) updates beta with every fast step; true: only at an episode's last step (one
  // Adam step per episode, the policy's own timescale; see config.proto beta_per_episode).
  bool beta_per_episode = false;
  IntrinsicTermsOn terms;
  uint64_t seed = 1;
};

// The paper profile's networks (LayerNorm + LeakyReLU) or the reference's (ReLU, orthogonal).
IntrinsicOptions PaperIntrinsicOptions(int joint_dim);
IntrinsicOptions ReferenceIntrinsicOptions(int joint_dim);

// Per-step values, for logging and tests.
struct IntrinsicTerms {
  double ns_t = 0, ns_next = 0;  // N_s(o_t), N_s(o_{t+1})
  double novelty = 0;            // N_d(t)
  double bonus = 0;              // b_s(t)
  double entropy = 0;            // c_s(t)
  double r_int = 0;
};

struct IntrinsicStats {
  double rnd_loss = 0, inverse_loss = 0, beta_loss = 0, beta = 0;
};

// eq. (Novelty).
double NoveltyDifference(double ns_t, double ns_next, double alpha);
// eq. (inr) with ablation switches: the product of the enabled state terms plus c_s.
double CombineIntrinsic(const IntrinsicTermsOn& on, double novelty, double bonus, double entropy);

// The episodic elliptical bonus b = h^T C h with C kept by Sherman–Morrison rank-1 updates
// (C <- C - u u^T / (1 + b), u = C h), reset to I / lambda at every episode start.
class EpisodicBonus {
 public:
  EpisodicBonus(int dim, double lambda);
  void Reset();
  // b_s for h under the current C, then adds h h^T to the sum (updates C).
  double ScoreAndAdd(std::span<const float> h);
  const Eigen::MatrixXd& inverse() const { return c_; }

 private:
  double lambda_;
  Eigen::MatrixXd c_;
  Eigen::VectorXd h_, u_;
};

class IntrinsicReward {
 public:
  explicit IntrinsicReward(const IntrinsicOptions& options);

  // Starts a new episode: resets the episodic matrix.
  void BeginEpisode();
  // Scores step t of the current episode (call in step order).
  IntrinsicTerms Score(std::span<const float> joint, std::span<const float> next_joint,
                       double joint_log_prob);
  // One fast-timescale update of f^, h and g, and beta, on a batch, learning rate lr.
  // episode_end: the step that triggers it ends an episode (beta_per_episode uses it).
  IntrinsicStats Update(const Batch& batch, double lr, bool episode_end = false);

  double beta() const;
  const IntrinsicOptions& options() const { return options_; }

  // Visits every trained or frozen parameter block and optimizer state (checkpoints):
  // (name, values, adam m, adam v, adam step*); frozen blocks have no optimizer (nulls).
  using Visitor = std::function<void(const std::string& name, nn::ParamBuffer<float>* values,
                                     nn::Adam<float>* adam)>;
  void VisitState(const Visitor& visit);
  // log beta (1 value) and its optimizer.
  nn::Vector<float>& log_beta() { return log_beta_; }
  nn::Adam<float>& beta_adam() { return beta_adam_; }

 private:
  double Novelty(const nn::Matrix<float>& x, nn::Matrix<float>* out_norms);
  double UpdateRnd(const Batch& batch, double lr);
  double UpdateInverse(const Batch& batch, double lr);
  double UpdateBeta(const Batch& batch, double lr);

  IntrinsicOptions options_;
  nn::Mlp<float> f_net_, fhat_net_, h_net_, g_net_;
  nn::ParamBuffer<float> f_, fhat_, h_, g_;
  nn::Adam<float> fhat_adam_, h_adam_, g_adam_, beta_adam_;
  nn::Vector<float> log_beta_, log_beta_grad_;
  EpisodicBonus bonus_;
  // Scratch (no allocation in steady state).
  nn::MlpCache<float> f_cache_, fhat_cache_, h_cache_, h_next_cache_, g_cache_;
  nn::Matrix<float> pair_, grad_, d_h_, d_g_in_;
};

}  // namespace cemrrl::learner
