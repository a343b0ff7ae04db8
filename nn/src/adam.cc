#include "cemrrl/nn/adam.h"

#include <cmath>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

template <typename T>
T GradNorm(const Eigen::Ref<const Vector<T>>& g) {
  // Accumulate in double: 1e5+ float squares lose digits otherwise.
  return static_cast<T>(std::sqrt(g.template cast<double>().squaredNorm()));
}

template <typename T>
T ClipGradNorm(double max_norm, Eigen::Ref<Vector<T>> g) {
  const T norm = GradNorm<T>(g);
  // torch.nn.utils.clip_grad_norm_: coef = max_norm / (norm + 1e-6), applied when < 1.
  const double coef = max_norm / (static_cast<double>(norm) + 1e-6);
  if (coef < 1.0) g *= static_cast<T>(coef);
  return norm;
}

template <typename T>
Adam<T>::Adam(int64_t size, AdamConfig config)
    : config_(config), m_(Vector<T>::Zero(size)), v_(Vector<T>::Zero(size)) {}

template <typename T>
T Adam<T>::Step(ParamBuffer<T>* p, double lr) {
  return Step(p->values(), p->grads(), lr);
}

template <typename T>
T Adam<T>::Step(Eigen::Ref<Vector<T>> params, Eigen::Ref<Vector<T>> grads, double lr) {
  CEMRRL_CHECK_MSG(params.size() == m_.size() && grads.size() == m_.size(),
                   "Adam state has %lld entries, params %lld, grads %lld",
                   static_cast<long long>(m_.size()), static_cast<long long>(params.size()),
                   static_cast<long long>(grads.size()));
  const T norm = config_.max_grad_norm > 0 ? ClipGradNorm<T>(config_.max_grad_norm, grads)
                                           : GradNorm<T>(grads);
  ++step_;
  const T b1 = static_cast<T>(config_.beta1);
  const T b2 = static_cast<T>(config_.beta2);
  // Bias corrections in double (b2^t underflows nothing, but float loses digits early).
  const double bc1 = 1.0 - std::pow(config_.beta1, static_cast<double>(step_));
  const double bc2 = 1.0 - std::pow(config_.beta2, static_cast<double>(step_));
  const T step_size = static_cast<T>(lr / bc1);
  const T inv_sqrt_bc2 = static_cast<T>(1.0 / std::sqrt(bc2));
  const T eps = static_cast<T>(config_.eps);
  m_.array() = b1 * m_.array() + (T(1) - b1) * grads.array();
  v_.array() = b2 * v_.array() + (T(1) - b2) * grads.array().square();
  // theta -= lr/bc1 * m / (sqrt(v)/sqrt(bc2) + eps)
  params.array() -= step_size * m_.array() / (v_.array().sqrt() * inv_sqrt_bc2 + eps);
  return norm;
}

template class Adam<float>;
template class Adam<double>;
template float GradNorm<float>(const Eigen::Ref<const Vector<float>>&);
template double GradNorm<double>(const Eigen::Ref<const Vector<double>>&);
template float ClipGradNorm<float>(double, Eigen::Ref<Vector<float>>);
template double ClipGradNorm<double>(double, Eigen::Ref<Vector<double>>);

}  // namespace cemrrl::nn
