#include "cemrrl/nn/policy.h"

#include <cmath>
#include <utility>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

// ---------------------------------------------------------------- ObsEncoder

template <typename T>
ObsEncoder<T>::ObsEncoder(ParamLayout* layout, const std::string& prefix, EncoderConfig config)
    : config_(config) {
  CEMRRL_CHECK_MSG(config_.obs_dim > 0, "ObsEncoder %s: obs_dim %d", prefix.c_str(),
                   config_.obs_dim);
  if (!config_.attention) return;
  CEMRRL_CHECK_MSG(config_.rows >= 1 &&
                       config_.obs_dim == config_.self_dim + config_.rows * config_.row_dim,
                   "ObsEncoder %s: obs_dim %d != self %d + rows %d x row %d", prefix.c_str(),
                   config_.obs_dim, config_.self_dim, config_.rows, config_.row_dim);
  config_.shape.in_dim = config_.row_dim;
  att_ = AttentionEncoder<T>(layout, prefix, config_.shape);
}

template <typename T>
int ObsEncoder<T>::out_dim() const {
  return config_.attention ? config_.self_dim + att_.out_dim() : config_.obs_dim;
}

template <typename T>
void ObsEncoder<T>::Init(ParamBuffer<T>* p, Rng* rng) const {
  if (config_.attention) att_.Init(p, rng);
}

template <typename T>
void ObsEncoder<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
                            Matrix<T>* features, ObsEncoderCache<T>* c) const {
  CEMRRL_CHECK_MSG(obs.rows() == config_.obs_dim, "observation has %d rows, expected %d",
                   static_cast<int>(obs.rows()), config_.obs_dim);
  if (!config_.attention) {
    *features = obs;
    return;
  }
  const int n = static_cast<int>(obs.cols());
  const int r = config_.rows, s = config_.self_dim, w = config_.row_dim;
  // Rows of sample j are the contiguous block obs(s.., j), read as a [row_dim, R] matrix.
  c->rows.resize(w, static_cast<Eigen::Index>(n) * r);
  for (int j = 0; j < n; ++j) {
    c->rows.middleCols(static_cast<Eigen::Index>(j) * r, r) =
        ConstMatrixMap<T>(obs.col(j).data() + s, w, r);
  }
  att_.Forward(p, c->rows, r, &c->pooled, &c->att);
  // features = [self ‖ mean-pooled attention output]
  features->resize(out_dim(), n);
  features->topRows(s) = obs.topRows(s);
  features->bottomRows(att_.out_dim()) = c->pooled;
}

template <typename T>
void ObsEncoder<T>::Backward(ParamBuffer<T>* p, ObsEncoderCache<T>* c,
                             const ConstMatrixRef<T>& d_features) const {
  if (!config_.attention) return;  // no parameters
  c->d_pooled = d_features.bottomRows(att_.out_dim());
  att_.Backward(p, &c->att, c->d_pooled, nullptr, GradMode::kParamsOnly);
}

// ---------------------------------------------------------------- ActorNet

template <typename T>
ActorNet<T>::ActorNet(ParamLayout* layout, const std::string& prefix, ActorConfig config)
    : config_(std::move(config)) {
  encoder_ = ObsEncoder<T>(layout, prefix + ".enc", config_.encoder);
  MlpConfig mlp;
  mlp.sizes.push_back(encoder_.out_dim());
  mlp.sizes.insert(mlp.sizes.end(), config_.hidden.begin(), config_.hidden.end());
  mlp.sizes.push_back(2 * config_.action_dim);
  mlp.activation = Activation::kRelu;
  mlp_ = Mlp<T>(layout, prefix + ".mlp", std::move(mlp));
}

template <typename T>
void ActorNet<T>::Init(ParamBuffer<T>* p, Rng* rng) const {
  encoder_.Init(p, rng);
  mlp_.InitDefault(p, rng);
}

template <typename T>
const Matrix<T>& ActorNet<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
                                      ActorCache<T>* c) const {
  if (!encoder_.attention()) return mlp_.Forward(p, obs, &c->mlp);
  encoder_.Forward(p, obs, &c->features, &c->enc);
  return mlp_.Forward(p, c->features, &c->mlp);
}

template <typename T>
void ActorNet<T>::Sample(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
                         const ConstMatrixRef<T>& eps, ActorCache<T>* c) const {
  const Matrix<T>& trunk = Forward(p, obs, c);
  SquashedGaussianSample<T>(trunk, eps, &c->dist);
}

template <typename T>
void ActorNet<T>::Backward(ParamBuffer<T>* p, ActorCache<T>* c,
                           const ConstMatrixRef<T>& d_action,
                           const Eigen::Ref<const RowVector<T>>& d_log_prob) const {
  SquashedGaussianBackward<T>(c->dist, d_action, d_log_prob, &c->d_trunk);
  BackwardTrunk(p, c, c->d_trunk);
}

template <typename T>
void ActorNet<T>::BackwardTrunk(ParamBuffer<T>* p, ActorCache<T>* c,
                                const ConstMatrixRef<T>& d_trunk) const {
  if (!encoder_.attention()) {
    mlp_.Backward(p, &c->mlp, d_trunk, nullptr, GradMode::kParamsOnly);
    return;
  }
  mlp_.Backward(p, &c->mlp, d_trunk, &c->d_features, GradMode::kParamsAndInput);
  encoder_.Backward(p, &c->enc, c->d_features);
}

// ---------------------------------------------------------------- QNet

template <typename T>
QNet<T>::QNet(ParamLayout* layout, const std::string& prefix, ActorConfig config)
    : config_(std::move(config)) {
  CEMRRL_CHECK_MSG(config_.actions.size() > 0, "QNet %s: no discrete actions", prefix.c_str());
  encoder_ = ObsEncoder<T>(layout, prefix + ".enc", config_.encoder);
  MlpConfig mlp;
  mlp.sizes.push_back(encoder_.out_dim());
  mlp.sizes.insert(mlp.sizes.end(), config_.hidden.begin(), config_.hidden.end());
  mlp.sizes.push_back(config_.actions.size());
  mlp.activation = Activation::kRelu;
  mlp_ = Mlp<T>(layout, prefix + ".mlp", std::move(mlp));
}

template <typename T>
void ActorNet<T>::ZeroMeanOutput(ParamBuffer<T>* p) const {
  const Linear<T>& last = mlp_.linear(mlp_.num_linear() - 1);
  p->value(last.weight_index()).topRows(config_.action_dim).setZero();
  p->value(last.bias_index()).topRows(config_.action_dim).setZero();
}

template <typename T>
void QNet<T>::Init(ParamBuffer<T>* p, Rng* rng) const {
  encoder_.Init(p, rng);
  mlp_.InitDefault(p, rng);
}

template <typename T>
const Matrix<T>& QNet<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& obs,
                                  QCache<T>* c) const {
  if (!encoder_.attention()) return mlp_.Forward(p, obs, &c->mlp);
  encoder_.Forward(p, obs, &c->features, &c->enc);
  return mlp_.Forward(p, c->features, &c->mlp);
}

template <typename T>
void QNet<T>::Backward(ParamBuffer<T>* p, QCache<T>* c, const ConstMatrixRef<T>& dq) const {
  if (!encoder_.attention()) {
    mlp_.Backward(p, &c->mlp, dq, nullptr, GradMode::kParamsOnly);
    return;
  }
  mlp_.Backward(p, &c->mlp, dq, &c->d_features, GradMode::kParamsAndInput);
  encoder_.Backward(p, &c->enc, c->d_features);
}

// ---------------------------------------------------------------- Policy

const char* PolicyPrefix(const ActorConfig& config) {
  return config.head == PolicyHead::kEpsilonGreedyQ ? "q" : "actor";
}

ParamLayout ActorLayout(const ActorConfig& config, const std::string& prefix) {
  ParamLayout layout;
  const std::string name = prefix.empty() ? PolicyPrefix(config) : prefix;
  if (config.head == PolicyHead::kEpsilonGreedyQ) {
    QNet<float> net(&layout, name, config);
  } else {
    ActorNet<float> net(&layout, name, config);
  }
  return layout;
}

Policy::Policy(ActorConfig config, uint64_t init_seed) : config_(std::move(config)) {
  ParamLayout layout;
  Rng rng(init_seed);
  if (config_.head == PolicyHead::kEpsilonGreedyQ) {
    qnet_ = QNet<float>(&layout, PolicyPrefix(config_), config_);
    params_ = ParamBuffer<float>(std::move(layout));
    qnet_.Init(&params_, &rng);
  } else {
    net_ = ActorNet<float>(&layout, PolicyPrefix(config_), config_);
    params_ = ParamBuffer<float>(std::move(layout));
    net_.Init(&params_, &rng);
  }
  eps_ = Matrix<float>::Zero(config_.action_dim, 1);
  SetVersion(0);
}

void Policy::SetVersion(int64_t version) { epsilon_ = config_.epsilon.At(version); }

std::span<const float> Policy::values() const {
  return {params_.values().data(), static_cast<size_t>(params_.size())};
}

Status Policy::LoadValues(std::span<const float> flat, uint64_t fingerprint) {
  return params_.LoadValues(flat, fingerprint);
}

void Policy::Act(std::span<const float> obs, Rng* rng, bool deterministic,
                 std::span<float> action, float* log_prob) {
  const int a = config_.action_dim;
  CEMRRL_CHECK_MSG(static_cast<int>(obs.size()) == obs_dim(), "Act: obs has %d values, expected %d",
                   static_cast<int>(obs.size()), obs_dim());
  CEMRRL_CHECK(static_cast<int>(action.size()) == a);
  if (config_.head == PolicyHead::kEpsilonGreedyQ) {
    const ConstMatrixMap<float> x(obs.data(), obs_dim(), 1);
    const Matrix<float>& q = qnet_.Forward(params_, x, &qcache_);
    const int greedy = Argmax<float>(q.col(0));
    double p = 1.0;
    const int k = deterministic ? greedy
                                : EpsilonGreedy(greedy, qnet_.num_actions(), epsilon_, rng, &p);
    for (int i = 0; i < a; ++i) action[i] = config_.actions.table[k][i];
    if (log_prob != nullptr) *log_prob = static_cast<float>(std::log(p));
    return;
  }
  // Deterministic = the sample at eps = 0: a = tanh(mu), with its log-prob.
  if (deterministic) {
    eps_.setZero();
  } else {
    FillStandardNormal(rng, &eps_);
  }
  const ConstMatrixMap<float> x(obs.data(), obs_dim(), 1);
  net_.Sample(params_, x, eps_, &cache_);
  for (int i = 0; i < a; ++i) action[i] = cache_.dist.action(i, 0);
  if (log_prob != nullptr) *log_prob = cache_.dist.log_prob(0);
}

template class ObsEncoder<float>;
template class ObsEncoder<double>;
template class ActorNet<float>;
template class ActorNet<double>;
template class QNet<float>;
template class QNet<double>;

}  // namespace cemrrl::nn
