#include "cemrrl/learner/sac_losses.h"

#include "cemrrl/base/check.h"
#include "cemrrl/nn/loss.h"
#include "cemrrl/nn/squashed_gaussian.h"
#include "cemrrl/nn/twin_q.h"

namespace cemrrl::learner {

template <typename T>
void SampleNextActions(const std::array<SacAgent<T>, kRobots>& agents, Rng* rng,
                       SacInputs<T>* in, SacScratch<T>* s) {
  const int b = in->size();
  in->next_action.resize(kJointAction, b);
  in->next_log_prob.resize(kRobots, b);
  s->eps.resize(kActionDim, b);
  for (int k = 0; k < kRobots; ++k) {
    // a'^k = tanh(mu^k(o'^k) + sigma^k(o'^k) eps), fresh eps
    nn::FillStandardNormal(rng, &s->eps);
    agents[k].actor.Sample(agents[k].actor_params, in->next_obs.middleCols(k * b, b), s->eps,
                           &s->actor);
    in->next_action.middleRows(kActionDim * k, kActionDim) = s->actor.dist.action;
    in->next_log_prob.row(k) = s->actor.dist.log_prob;
  }
}

template <typename T>
T CriticLoss(const SacOptions& o, int i, const SacInputs<T>& in, SacAgent<T>* agent,
             SacScratch<T>* s, T* mean_q) {
  const T alpha = agent->alpha();
  const T gamma = static_cast<T>(o.gamma_step);
  const T scale = static_cast<T>(o.reward_scale);
  const T c = static_cast<T>(o.intrinsic_coef);

  // min Q'^i(o', a') from the target critic, a' from all current actors.
  const nn::Matrix<T>& q_next =
      agent->critic.Forward(agent->target_params, in.next_obs, in.next_action, &s->target);
  nn::MinQ<T>(q_next, &s->min_q_next);

  // Soft next value; CEMRRL already has the entropy bonus in r_int (no -alpha log pi).
  if (o.entropy_in_reward) {
    s->next_value = s->min_q_next;
  } else {
    s->next_value = s->min_q_next - alpha * in.next_log_prob.row(i);
  }

  // target_q = s (r_ext^i + c r_int) + (1 - terminated) gamma next_value (timeouts bootstrap)
  s->target_q = (scale * (in.reward.row(i) + c * in.r_int)).array() +
                gamma * (T(1) - in.terminated.array()) * s->next_value.array();
  // A follower's episode does not end at the leader's goal: bootstrap there too.
  if (o.followers_bootstrap_at_goal && i > 0) {
    CEMRRL_CHECK(in.success.size() == in.terminated.size());
    s->target_q.array() += gamma * in.success.array() * s->next_value.array();
  }

  // Twin-Q regression on the stored joint action.
  const nn::Matrix<T>& q = agent->critic.Forward(agent->critic_params, in.obs, in.action,
                                                 &s->critic);
  nn::MinQ<T>(q, &s->min_q);
  *mean_q = s->min_q.mean();
  agent->critic_params.ZeroGrad();
  const T qf_loss = nn::TwinQLoss<T>(q, s->target_q, &s->q_grad);
  agent->critic.Backward(&agent->critic_params, &s->critic, s->q_grad);
  return qf_loss;
}

template <typename T>
T ActorLoss(int i, const SacInputs<T>& in, const nn::ConstMatrixRef<T>& eps, T coef,
            SacAgent<T>* agent, SacScratch<T>* s, T* mean_log_prob) {
  const int b = in.size();
  // a~^i = tanh(mu + sigma eps) on o^i (reparameterised); a^{-i} stay the batch's.
  agent->actor.Sample(agent->actor_params, in.obs.middleCols(i * b, b), eps, &s->actor);
  const nn::RowVector<T>& log_pi = s->actor.dist.log_prob;
  s->joint_action = in.action;
  s->joint_action.middleRows(kActionDim * i, kActionDim) = s->actor.dist.action;

  // min Q^i(o, a~^i, a^{-i}) with the just-updated critic.
  const nn::Matrix<T>& q_pi =
      agent->critic.Forward(agent->critic_params, in.obs, s->joint_action, &s->critic);
  nn::MinQ<T>(q_pi, &s->min_q);

  // actor_loss = E[coef log pi - min Q]
  s->per_sample = coef * log_pi - s->min_q;
  const T actor_loss = nn::MeanLoss<T>(s->per_sample, &s->d_mean);
  *mean_log_prob = log_pi.mean();

  // dL/da~ through the frozen critic: d(-min Q)/dq, then dQ/da (kInputOnly).
  s->d_min = -s->d_mean;
  nn::MinQBackward<T>(q_pi, s->d_min, &s->q_grad);
  agent->critic.ActionGrad(&agent->critic_params, &s->critic, s->q_grad, i, &s->d_action);
  // dL/dlog pi = coef / B
  s->d_log_prob = coef * s->d_mean;
  agent->actor_params.ZeroGrad();
  agent->actor.Backward(&agent->actor_params, &s->actor, s->d_action, s->d_log_prob);
  return actor_loss;
}

template <typename T>
T CloneLoss(const nn::ConstMatrixRef<T>& obs, const nn::ConstMatrixRef<T>& action, T scale,
            CloneObjective objective, SacAgent<T>* agent, SacScratch<T>* s,
            const nn::RowVector<T>* weights) {
  CEMRRL_CHECK(weights == nullptr || (objective == CloneObjective::kSquaredError &&
                                      weights->cols() == action.cols()));
  const nn::Matrix<T>& trunk = agent->actor.Forward(agent->actor_params, obs, &s->clone);
  const T batch = static_cast<T>(action.cols());
  T loss = 0;
  if (objective == CloneObjective::kSquaredError) {
    // Only mu learns: sigma is left to the SAC loss, and every sample weighs the same.
    s->clone_u = trunk.topRows(kActionDim).array().tanh().matrix();  // the mode tanh(mu)
    const auto diff = (s->clone_u - action).array();
    s->clone_d_trunk.setZero(trunk.rows(), trunk.cols());
    s->clone_d_trunk.topRows(kActionDim) =
        (T(2) * scale / batch * diff * (T(1) - s->clone_u.array().square())).matrix();
    if (weights != nullptr) {
      loss = (diff.square().colwise().sum() * weights->array()).mean();
      s->clone_d_trunk.topRows(kActionDim).array().rowwise() *= weights->array();
    } else {
      loss = diff.square().colwise().sum().mean();
    }
  } else {
    const T bound = static_cast<T>(kCloneActionBound);
    s->clone_u = action.array().max(-bound).min(bound).atanh().matrix();
    nn::SquashedGaussianLogProb<T>(trunk, s->clone_u, &s->clone_log_prob, &s->clone_d_trunk);
    // d(-mean log pi)/d trunk = -(d log pi / d trunk) / B, times the caller's weight.
    s->clone_d_trunk *= -scale / batch;
    loss = -s->clone_log_prob.mean();
  }
  agent->actor.BackwardTrunk(&agent->actor_params, &s->clone, s->clone_d_trunk);
  return loss;
}

template <typename T>
T QFilterWeights(int i, const SacInputs<T>& in, const nn::ConstMatrixRef<T>& anchor_action,
                 SacAgent<T>* agent, SacScratch<T>* s) {
  CEMRRL_CHECK(s->min_q.cols() == in.size() && anchor_action.cols() == in.size());
  s->joint_action = in.action;
  s->joint_action.middleRows(kActionDim * i, kActionDim) = anchor_action;
  const nn::Matrix<T>& q_anchor =
      agent->critic.Forward(agent->critic_params, in.obs, s->joint_action, &s->critic);
  nn::MinQ<T>(q_anchor, &s->anchor_q);
  s->anchor_weights = (s->anchor_q.array() >= s->min_q.array()).template cast<T>().matrix();
  return s->anchor_weights.mean();
}

template <typename T>
T TemperatureLoss(double target_entropy, T mean_log_prob, SacAgent<T>* agent) {
  const T log_alpha = agent->log_alpha.values()(0);
  // alpha_loss = -log alpha (E[log pi] + H-bar); d/dlog alpha = -(E[log pi] + H-bar)
  const T entropy_gap = mean_log_prob + static_cast<T>(target_entropy);
  agent->log_alpha.grads()(0) = -entropy_gap;
  return -log_alpha * entropy_gap;
}

#define CEMRRL_SAC_INSTANTIATE(T)                                                            \
  template void SampleNextActions<T>(const std::array<SacAgent<T>, kRobots>&, Rng*,          \
                                     SacInputs<T>*, SacScratch<T>*);                         \
  template T CriticLoss<T>(const SacOptions&, int, const SacInputs<T>&, SacAgent<T>*,       \
                           SacScratch<T>*, T*);                                              \
  template T ActorLoss<T>(int, const SacInputs<T>&, const nn::ConstMatrixRef<T>&, T,        \
                          SacAgent<T>*, SacScratch<T>*, T*);                                 \
  template T CloneLoss<T>(const nn::ConstMatrixRef<T>&, const nn::ConstMatrixRef<T>&, T,      \
                          CloneObjective, SacAgent<T>*, SacScratch<T>*,                      \
                          const nn::RowVector<T>*);                                          \
  template T QFilterWeights<T>(int, const SacInputs<T>&, const nn::ConstMatrixRef<T>&,        \
                               SacAgent<T>*, SacScratch<T>*);                                \
  template T TemperatureLoss<T>(double, T, SacAgent<T>*);
CEMRRL_SAC_INSTANTIATE(float)
CEMRRL_SAC_INSTANTIATE(double)
#undef CEMRRL_SAC_INSTANTIATE

}  // namespace cemrrl::learner
