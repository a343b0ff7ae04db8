#include "cemrrl/nn/layer_norm.h"

#include <cmath>
#include <utility>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

template <typename T>
LayerNorm<T>::LayerNorm(ParamLayout* layout, const std::string& prefix, int features)
    : features_(features) {
  gain_ = layout->Add(prefix + ".gain", "LayerNorm", features, 1);
  bias_ = layout->Add(prefix + ".bias", "LayerNorm", features, 1);
}

template <typename T>
void LayerNorm<T>::Init(ParamBuffer<T>* p) const {
  p->value(gain_).setOnes();
  p->value(bias_).setZero();
}

template <typename T>
void LayerNorm<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x, Matrix<T>* y,
                           LayerNormCache<T>* cache) const {
  CEMRRL_CHECK_MSG(x.rows() == features_, "LayerNorm input has %d rows, expected %d",
                   static_cast<int>(x.rows()), features_);
  const Eigen::Index n = x.cols();
  const T inv_f = T(1) / static_cast<T>(features_);
  cache->xhat.resize(features_, n);
  cache->rstd.resize(n);
  const ConstMatrixMap<T> gain = p.value(gain_);
  const ConstMatrixMap<T> bias = p.value(bias_);
  if (y->data() != x.data()) y->resize(features_, n);
  // Per sample, while its column is in L1: mean, biased variance, xhat = (x - mean) * rstd,
  // y = gain * xhat + bias (x is fully read before y's column is written, so y may alias x).
  for (Eigen::Index j = 0; j < n; ++j) {
    const T mean = x.col(j).sum() * inv_f;
    cache->xhat.col(j) = x.col(j).array() - mean;
    const T var = cache->xhat.col(j).squaredNorm() * inv_f;
    const T rstd = T(1) / std::sqrt(var + static_cast<T>(kLayerNormEps));
    cache->rstd(j) = rstd;
    cache->xhat.col(j) *= rstd;
    y->col(j).array() = gain.col(0).array() * cache->xhat.col(j).array() + bias.col(0).array();
  }
}

template <typename T>
void LayerNorm<T>::Backward(ParamBuffer<T>* p, const LayerNormCache<T>& cache,
                            const ConstMatrixRef<T>& dy, Matrix<T>* dx, GradMode mode) const {
  const Eigen::Index n = dy.cols();
  CEMRRL_CHECK(dy.rows() == features_ && cache.xhat.cols() == n);
  const bool param_grads = WantParamGrads(mode);
  const bool input_grad = WantInputGrad(mode);
  CEMRRL_CHECK(!input_grad || dx != nullptr);
  const ConstMatrixMap<T> gain = std::as_const(*p).value(gain_);
  MatrixMap<T> d_gain = p->grad(gain_);
  MatrixMap<T> d_bias = p->grad(bias_);
  const T inv_f = T(1) / static_cast<T>(features_);
  if (input_grad && dx->data() != dy.data()) dx->resize(features_, n);
  // Per sample (one pass over each column, dy read before dx may overwrite it):
  //   d gain += dy * xhat, d bias += dy,
  //   dx = rstd * (g - mean(g) - xhat * mean(g * xhat)), g = dy * gain.
  for (Eigen::Index j = 0; j < n; ++j) {
    if (param_grads) {
      d_gain.col(0).array() += dy.col(j).array() * cache.xhat.col(j).array();
      d_bias.col(0) += dy.col(j);
    }
    if (!input_grad) continue;
    const T m1 = (dy.col(j).array() * gain.col(0).array()).sum() * inv_f;
    const T m2 =
        (dy.col(j).array() * gain.col(0).array() * cache.xhat.col(j).array()).sum() * inv_f;
    dx->col(j).array() = cache.rstd(j) * (dy.col(j).array() * gain.col(0).array() - m1 -
                                          cache.xhat.col(j).array() * m2);
  }
}

template class LayerNorm<float>;
template class LayerNorm<double>;

}  // namespace cemrrl::nn
