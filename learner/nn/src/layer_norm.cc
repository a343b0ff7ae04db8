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
  // Per sample: mean, biased variance, xhat = (x - mean) * rstd.
  for (Eigen::Index j = 0; j < n; ++j) {
    const T mean = x.col(j).sum() * inv_f;
    cache->xhat.col(j) = x.col(j).array() - mean;
    const T var = cache->xhat.col(j).squaredNorm() * inv_f;
    const T rstd = T(1) / std::sqrt(var + static_cast<T>(kLayerNormEps));
    cache->rstd(j) = rstd;
    cache->xhat.col(j) *= rstd;
  }
  const ConstMatrixMap<T> gain = p.value(gain_);
  const ConstMatrixMap<T> bias = p.value(bias_);
  y->resize(features_, n);
  // y = gain * xhat + bias
  y->array() = (cache->xhat.array().colwise() * gain.col(0).array()).colwise() +
               bias.col(0).array();
}

template <typename T>
void LayerNorm<T>::Backward(ParamBuffer<T>* p, const LayerNormCache<T>& cache,
                            const ConstMatrixRef<T>& dy, Matrix<T>* dx, GradMode mode) const {
  const Eigen::Index n = dy.cols();
  CEMRRL_CHECK(dy.rows() == features_ && cache.xhat.cols() == n);
  if (WantParamGrads(mode)) {
    p->grad(gain_).col(0).noalias() += (dy.array() * cache.xhat.array()).matrix().rowwise().sum();
    p->grad(bias_).col(0).noalias() += dy.rowwise().sum();
  }
  if (!WantInputGrad(mode)) return;
  CEMRRL_CHECK(dx != nullptr);
  const ConstMatrixMap<T> gain = std::as_const(*p).value(gain_);
  const T inv_f = T(1) / static_cast<T>(features_);
  if (dx->data() != dy.data()) dx->resize(features_, n);
  // dx = rstd * (g - mean(g) - xhat * mean(g * xhat)), g = dy * gain, per sample.
  for (Eigen::Index j = 0; j < n; ++j) {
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
