#include "cemrrl/nn/loss.h"

#include <algorithm>
#include <cmath>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {
namespace {

template <typename T>
void CheckSameShape(const In<T>& a, const In<T>& b) {
  CEMRRL_CHECK_MSG(a.rows() == b.rows() && a.cols() == b.cols(), "loss shapes %dx%d vs %dx%d",
                   static_cast<int>(a.rows()), static_cast<int>(a.cols()),
                   static_cast<int>(b.rows()), static_cast<int>(b.cols()));
}

}  // namespace

template <typename T>
T MseLoss(const In<T>& pred, const In<T>& target, Matrix<T>* grad) {
  CheckSameShape<T>(pred, target);
  const T inv_n = T(1) / static_cast<T>(pred.size());
  if (grad != nullptr) *grad = (T(2) * inv_n) * (pred - target);
  return (pred - target).squaredNorm() * inv_n;
}

template <typename T>
T SquaredErrorLoss(const In<T>& pred, const In<T>& target,
                   Matrix<T>* grad) {
  CheckSameShape<T>(pred, target);
  const T inv_b = T(1) / static_cast<T>(pred.cols());
  if (grad != nullptr) *grad = (T(2) * inv_b) * (pred - target);
  return (pred - target).squaredNorm() * inv_b;
}

template <typename T>
T L2NormLoss(const In<T>& pred, const In<T>& target, Matrix<T>* grad,
             RowVector<T>* norms) {
  CheckSameShape<T>(pred, target);
  const Eigen::Index n = pred.cols();
  const T inv_b = T(1) / static_cast<T>(n);
  if (grad != nullptr) grad->resize(pred.rows(), n);
  if (norms != nullptr) norms->resize(n);
  T total = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    // N_s = ||f^(o) - f(o)||_2; d N_s / d pred = (pred - target) / N_s
    const T norm = (pred.col(j) - target.col(j)).norm();
    total += norm;
    if (norms != nullptr) (*norms)(j) = norm;
    if (grad != nullptr) {
      if (norm > T(0)) {
        grad->col(j) = (inv_b / norm) * (pred.col(j) - target.col(j));
      } else {
        grad->col(j).setZero();
      }
    }
  }
  return total * inv_b;
}

template <typename T>
T TwinQLoss(const In<T>& q, const RowIn<T>& y,
            Matrix<T>* grad) {
  CEMRRL_CHECK(q.rows() == 2 && y.cols() == q.cols());
  const T inv_b = T(1) / static_cast<T>(q.cols());
  if (grad != nullptr) *grad = (T(2) * inv_b) * (q.rowwise() - y);
  return (q.rowwise() - y).squaredNorm() * inv_b;
}

template <typename T>
T HuberLoss(const In<T>& pred, const In<T>& target, std::type_identity_t<T> delta,
            Matrix<T>* grad) {
  CheckSameShape<T>(pred, target);
  CEMRRL_CHECK(delta > T(0));
  const T inv_n = T(1) / static_cast<T>(pred.size());
  if (grad != nullptr) grad->resize(pred.rows(), pred.cols());
  T total = 0;
  for (Eigen::Index j = 0; j < pred.cols(); ++j) {
    for (Eigen::Index i = 0; i < pred.rows(); ++i) {
      const T e = pred(i, j) - target(i, j);
      const T a = std::abs(e);
      total += a <= delta ? T(0.5) * e * e : delta * (a - T(0.5) * delta);
      if (grad != nullptr) (*grad)(i, j) = std::clamp(e, -delta, delta) * inv_n;
    }
  }
  return total * inv_n;
}

template <typename T>
T MeanLoss(const RowIn<T>& per_sample, RowVector<T>* grad) {
  const T inv_b = T(1) / static_cast<T>(per_sample.cols());
  if (grad != nullptr) grad->setConstant(per_sample.cols(), inv_b);
  return per_sample.sum() * inv_b;
}

#define CEMRRL_NN_INSTANTIATE(T)                                                            \
  template T MseLoss<T>(const In<T>&, const In<T>&, Matrix<T>*);    \
  template T SquaredErrorLoss<T>(const In<T>&, const In<T>&,        \
                                 Matrix<T>*);                                               \
  template T L2NormLoss<T>(const In<T>&, const In<T>&, Matrix<T>*,  \
                           RowVector<T>*);                                                  \
  template T TwinQLoss<T>(const In<T>&, const RowIn<T>&,  \
                          Matrix<T>*);                                                      \
  template T HuberLoss<T>(const In<T>&, const In<T>&, std::type_identity_t<T>, Matrix<T>*); \
  template T MeanLoss<T>(const RowIn<T>&, RowVector<T>*);
CEMRRL_NN_INSTANTIATE(float)
CEMRRL_NN_INSTANTIATE(double)
#undef CEMRRL_NN_INSTANTIATE

}  // namespace cemrrl::nn
