#include "cemrrl/nn/mlp.h"

#include <utility>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

template <typename T>
Mlp<T>::Mlp(ParamLayout* layout, const std::string& prefix, MlpConfig config)
    : config_(std::move(config)) {
  CEMRRL_CHECK_MSG(config_.sizes.size() >= 2, "Mlp %s needs at least {in, out}", prefix.c_str());
  layout->AddTag("Mlp(" + prefix + "):" + std::string(ActivationName(config_.activation)) +
                 (config_.layer_norm ? "+LayerNorm" : ""));
  const int n = static_cast<int>(config_.sizes.size()) - 1;
  for (int k = 0; k < n; ++k) {
    const std::string name = prefix + ".l" + std::to_string(k);
    linear_.emplace_back(layout, name, config_.sizes[k], config_.sizes[k + 1]);
    if (config_.layer_norm && k + 1 < n) {
      norm_.emplace_back(layout, prefix + ".ln" + std::to_string(k), config_.sizes[k + 1]);
    }
  }
}

template <typename T>
void Mlp<T>::InitDefault(ParamBuffer<T>* p, Rng* rng) const {
  for (const Linear<T>& l : linear_) l.InitDefault(p, rng);
  for (const LayerNorm<T>& n : norm_) n.Init(p);
}

template <typename T>
void Mlp<T>::InitOrthogonal(ParamBuffer<T>* p, Rng* rng, double hidden_gain,
                            double output_gain) const {
  for (int k = 0; k < num_linear(); ++k) {
    const bool last = k + 1 == num_linear();
    linear_[k].InitOrthogonal(p, last ? output_gain : hidden_gain, rng);
  }
  for (const LayerNorm<T>& n : norm_) n.Init(p);
}

template <typename T>
const Matrix<T>& Mlp<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x,
                                 MlpCache<T>* cache) const {
  const int hidden = num_linear() - 1;
  cache->input = x;
  cache->hidden.resize(hidden);
  if (config_.layer_norm) cache->ln.resize(hidden);
  const Matrix<T>* h = &cache->input;
  // Hidden layers: Linear -> [LayerNorm] -> activation, in place in hidden[k].
  for (int k = 0; k < hidden; ++k) {
    Matrix<T>& z = cache->hidden[k];
    linear_[k].Forward(p, *h, &z);
    if (config_.layer_norm) norm_[k].Forward(p, z, &z, &cache->ln[k]);
    ActivationForwardInPlace(config_.activation, &z);
    h = &z;
  }
  linear_.back().Forward(p, *h, &cache->output);
  return cache->output;
}

template <typename T>
void Mlp<T>::Backward(ParamBuffer<T>* p, MlpCache<T>* cache, const ConstMatrixRef<T>& dy,
                      Matrix<T>* dx, GradMode mode) const {
  const GradMode inner = mode == GradMode::kInputOnly ? GradMode::kInputOnly
                                                      : GradMode::kParamsAndInput;
  Matrix<T>* cur = &cache->scratch_a;    // dL/d(input of layer k+1)
  Matrix<T>* other = &cache->scratch_b;  // being written
  for (int k = num_linear() - 1; k >= 0; --k) {
    const Matrix<T>& x = k == 0 ? cache->input : cache->hidden[k - 1];
    const bool top = k == num_linear() - 1;
    if (k == 0) {
      if (top) {
        linear_[k].Backward(p, x, dy, dx, mode);
      } else {
        linear_[k].Backward(p, x, *cur, dx, mode);
      }
      break;
    }
    if (top) {
      linear_[k].Backward(p, x, dy, other, inner);
    } else {
      linear_[k].Backward(p, x, *cur, other, inner);
    }
    // Through hidden layer k-1: activation (from its output), then LayerNorm.
    ActivationBackwardInPlace<T>(config_.activation, cache->hidden[k - 1], other);
    if (config_.layer_norm) norm_[k - 1].Backward(p, cache->ln[k - 1], *other, other, inner);
    std::swap(cur, other);
  }
}

template <typename T>
double Mlp<T>::ForwardFlops(int batch) const {
  double flops = 0;
  for (const Linear<T>& l : linear_) flops += 2.0 * l.in() * l.out() * batch;
  return flops;
}

template class Mlp<float>;
template class Mlp<double>;

}  // namespace cemrrl::nn
