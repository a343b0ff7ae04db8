// LayerNorm over the features of each sample (each column): y = gain * (x - mean) / sqrt(var
// + eps) + bias, biased variance, eps 1e-5 (PyTorch). gain [F, 1] init 1, bias [F, 1] init 0.
#pragma once

#include <string>

#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

inline constexpr double kLayerNormEps = 1e-5;

// What backward needs from one forward call (keep one per batch in flight).
template <typename T>
struct LayerNormCache {
  Matrix<T> xhat;     // [F, batch] normalised input
  RowVector<T> rstd;  // [1, batch] 1 / sqrt(var + eps)
};

template <typename T>
class LayerNorm {
 public:
  LayerNorm() = default;
  // Declares "<prefix>.gain" and "<prefix>.bias", both [features, 1] (kind "LayerNorm").
  LayerNorm(ParamLayout* layout, const std::string& prefix, int features);

  int features() const { return features_; }
  // gain = 1, bias = 0.
  void Init(ParamBuffer<T>* p) const;

  // *y = LayerNorm(x), fills the cache; y may alias x.
  void Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x, Matrix<T>* y,
               LayerNormCache<T>* cache) const;
  // Accumulates d gain, d bias (unless kInputOnly) and sets *dx (unless kParamsOnly); dx may
  // alias dy.
  void Backward(ParamBuffer<T>* p, const LayerNormCache<T>& cache, const ConstMatrixRef<T>& dy,
                Matrix<T>* dx, GradMode mode = GradMode::kParamsAndInput) const;

 private:
  int features_ = 0;
  int gain_ = -1;
  int bias_ = -1;
};

extern template class LayerNorm<float>;
extern template class LayerNorm<double>;

}  // namespace cemrrl::nn
