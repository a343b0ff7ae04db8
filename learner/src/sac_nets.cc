#include "cemrrl/learner/sac_nets.h"

#include <cmath>

#include "cemrrl/base/check.h"
#include "cemrrl/nn/twin_q.h"

namespace cemrrl::learner {

nn::EncoderConfig MakeEncoderConfig(const SacOptions& o) {
  nn::EncoderConfig e;
  e.obs_dim = o.dims.obs_dim;
  e.attention = o.attention;
  e.self_dim = o.dims.self_dim;
  e.rows = o.attention ? o.dims.att_rows : 0;
  e.row_dim = o.dims.row_dim;
  e.shape = o.attention_shape;
  return e;
}

nn::ActorConfig MakeActorConfig(const SacOptions& o) {
  nn::ActorConfig a;
  a.encoder = MakeEncoderConfig(o);
  a.hidden = o.actor_hidden;
  a.action_dim = kActionDim;
  return a;
}

template <typename T>
CriticNet<T>::CriticNet(nn::ParamLayout* layout, const std::string& prefix,
                        const nn::EncoderConfig& enc, const std::vector<int>& hidden,
                        CriticStyle style)
    : style_(style) {
  encoder_ = nn::ObsEncoder<T>(layout, prefix + ".enc", enc);
  nn::MlpConfig config = nn::TwinQConfig(kRobots * encoder_.out_dim() + kJointAction, hidden);
  config.layer_norm = style.layer_norm;
  if (!style.separate_twins) {
    mlp_ = nn::Mlp<T>(layout, prefix + ".mlp", std::move(config));
    return;
  }
  config.sizes.back() = 1;
  mlp_ = nn::Mlp<T>(layout, prefix + ".q1", config);
  mlp2_ = nn::Mlp<T>(layout, prefix + ".q2", std::move(config));
}

template <typename T>
void CriticNet<T>::Init(nn::ParamBuffer<T>* p, Rng* rng) const {
  encoder_.Init(p, rng);
  mlp_.InitDefault(p, rng);
  if (style_.separate_twins) mlp2_.InitDefault(p, rng);
}

template <typename T>
const nn::Matrix<T>& CriticNet<T>::Forward(const nn::ParamBuffer<T>& p,
                                           const nn::ConstMatrixRef<T>& obs,
                                           const nn::ConstMatrixRef<T>& action,
                                           CriticCache<T>* c) const {
  const int b = static_cast<int>(action.cols());
  const int f = feature_dim();
  CEMRRL_CHECK_MSG(obs.cols() == kRobots * b && action.rows() == kJointAction,
                   "critic: obs [%d, %d] / action [%d, %d] for batch %d",
                   static_cast<int>(obs.rows()), static_cast<int>(obs.cols()),
                   static_cast<int>(action.rows()), b, b);
  if (encoder_.attention()) encoder_.Forward(p, obs, &c->features, &c->enc);
  // input = [features(o^0) ‖ features(o^1) ‖ features(o^2) ‖ a], one column per sample
  c->input.resize(mlp_.in(), b);
  for (int k = 0; k < kRobots; ++k) {
    if (encoder_.attention()) {
      c->input.middleRows(k * f, f) = c->features.middleCols(k * b, b);
    } else {
      c->input.middleRows(k * f, f) = obs.middleCols(k * b, b);
    }
  }
  c->input.bottomRows(kJointAction) = action;
  if (!style_.separate_twins) return mlp_.Forward(p, c->input, &c->mlp);
  c->q.resize(2, b);
  c->q.row(0) = mlp_.Forward(p, c->input, &c->mlp);
  c->q.row(1) = mlp2_.Forward(p, c->input, &c->mlp2);
  return c->q;
}

template <typename T>
void CriticNet<T>::BackwardHeads(nn::ParamBuffer<T>* p, CriticCache<T>* c,
                                 const nn::ConstMatrixRef<T>& dq, nn::GradMode mode,
                                 bool want_input) const {
  if (!style_.separate_twins) {
    mlp_.Backward(p, &c->mlp, dq, want_input ? &c->d_input : nullptr, mode);
    return;
  }
  mlp_.Backward(p, &c->mlp, dq.row(0), want_input ? &c->d_input : nullptr, mode);
  mlp2_.Backward(p, &c->mlp2, dq.row(1), want_input ? &c->d_input2 : nullptr, mode);
  if (want_input) c->d_input += c->d_input2;
}

template <typename T>
void CriticNet<T>::Backward(nn::ParamBuffer<T>* p, CriticCache<T>* c,
                            const nn::ConstMatrixRef<T>& dq) const {
  if (!encoder_.attention()) {
    BackwardHeads(p, c, dq, nn::GradMode::kParamsOnly, false);
    return;
  }
  BackwardHeads(p, c, dq, nn::GradMode::kParamsAndInput, true);
  const int b = static_cast<int>(dq.cols());
  const int f = feature_dim();
  c->d_features.resize(f, kRobots * b);
  for (int k = 0; k < kRobots; ++k) {
    c->d_features.middleCols(k * b, b) = c->d_input.middleRows(k * f, f);
  }
  encoder_.Backward(p, &c->enc, c->d_features);
}

template <typename T>
void CriticNet<T>::ActionGrad(nn::ParamBuffer<T>* p, CriticCache<T>* c,
                              const nn::ConstMatrixRef<T>& dq, int robot,
                              nn::Matrix<T>* d_action) const {
  BackwardHeads(p, c, dq, nn::GradMode::kInputOnly, true);
  *d_action = c->d_input.middleRows(action_row(robot), kActionDim);
}

template <typename T>
SacAgent<T> MakeSacAgent(const SacOptions& o, Rng* rng) {
  SacAgent<T> a;
  nn::ParamLayout actor_layout;
  a.actor = nn::ActorNet<T>(&actor_layout, "actor", MakeActorConfig(o));
  a.actor_params = nn::ParamBuffer<T>(std::move(actor_layout));
  a.actor.Init(&a.actor_params, rng);
  if (o.zero_initial_mean) a.actor.ZeroMeanOutput(&a.actor_params);
  a.actor_adam = nn::Adam<T>(a.actor_params.size(), o.adam);

  nn::ParamLayout critic_layout;
  a.critic = CriticNet<T>(&critic_layout, "critic", MakeEncoderConfig(o), o.critic_hidden,
                          o.critic_style);
  a.critic_params = nn::ParamBuffer<T>(critic_layout);
  a.target_params = nn::ParamBuffer<T>(std::move(critic_layout));
  a.critic.Init(&a.critic_params, rng);
  a.target_params.CopyValuesFrom(a.critic_params);
  a.critic_adam = nn::Adam<T>(a.critic_params.size(), o.adam);

  CEMRRL_CHECK_MSG(o.initial_alpha > 0, "initial_alpha %g must be > 0", o.initial_alpha);
  nn::ParamLayout alpha_layout;
  alpha_layout.Add("log_alpha", "Temperature", 1, 1);
  a.log_alpha = nn::ParamBuffer<T>(std::move(alpha_layout));
  a.log_alpha.values()(0) = static_cast<T>(std::log(o.initial_alpha));
  a.alpha_adam = nn::Adam<T>(1, o.adam);
  return a;
}

template class CriticNet<float>;
template class CriticNet<double>;
template SacAgent<float> MakeSacAgent<float>(const SacOptions&, Rng*);
template SacAgent<double> MakeSacAgent<double>(const SacOptions&, Rng*);

}  // namespace cemrrl::learner
