#include "cemrrl/nn/linear.h"

#include <Eigen/QR>
#include <cmath>
#include <utility>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

template <typename T>
Linear<T>::Linear(ParamLayout* layout, const std::string& prefix, int in, int out)
    : in_(in), out_(out) {
  w_ = layout->Add(prefix + ".weight", "Linear", out, in);
  b_ = layout->Add(prefix + ".bias", "Linear", out, 1);
}

template <typename T>
void Linear<T>::InitDefault(ParamBuffer<T>* p, Rng* rng) const {
  // PyTorch nn.Linear.reset_parameters: kaiming_uniform(a=sqrt 5) == U(-1/sqrt(in), 1/sqrt(in))
  // for the weight, and the same bound for the bias.
  const double bound = 1.0 / std::sqrt(static_cast<double>(in_));
  MatrixMap<T> w = p->value(w_);
  for (Eigen::Index j = 0; j < w.cols(); ++j) {
    for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = static_cast<T>(rng->Uniform(-bound, bound));
  }
  MatrixMap<T> b = p->value(b_);
  for (Eigen::Index i = 0; i < b.rows(); ++i) b(i, 0) = static_cast<T>(rng->Uniform(-bound, bound));
}

template <typename T>
void OrthogonalFill(double gain, Rng* rng, MatrixMap<T> m) {
  // QR of a tall Gaussian matrix [max, min]; Q's columns are orthonormal. Multiplying column
  // j by sign(R_jj) makes the distribution uniform (Haar), as torch.nn.init.orthogonal_.
  const bool tall = m.rows() >= m.cols();
  const Eigen::Index n = tall ? m.rows() : m.cols();
  const Eigen::Index k = tall ? m.cols() : m.rows();
  Eigen::MatrixXd g(n, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) g(i, j) = rng->Normal();
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(n, k);
  const Eigen::MatrixXd r = qr.matrixQR();
  for (Eigen::Index j = 0; j < k; ++j) {
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  }
  q *= gain;
  if (tall) {
    m = q.cast<T>();
  } else {
    m = q.transpose().cast<T>();
  }
}

template <typename T>
void Linear<T>::InitOrthogonal(ParamBuffer<T>* p, double gain, Rng* rng) const {
  OrthogonalFill<T>(gain, rng, p->value(w_));
  p->value(b_).setZero();
}

template <typename T>
void Linear<T>::Forward(const ParamBuffer<T>& p, const ConstMatrixRef<T>& x, Matrix<T>* y) const {
  CEMRRL_CHECK_MSG(x.rows() == in_, "Linear input has %d rows, expected %d",
                   static_cast<int>(x.rows()), in_);
  const ConstMatrixMap<T> w = p.value(w_);
  const ConstMatrixMap<T> b = p.value(b_);
  y->resize(out_, x.cols());
  y->noalias() = w * x;
  y->colwise() += b.col(0);
}

template <typename T>
void Linear<T>::Backward(ParamBuffer<T>* p, const ConstMatrixRef<T>& x,
                         const ConstMatrixRef<T>& dy, Matrix<T>* dx, GradMode mode) const {
  CEMRRL_CHECK(dy.rows() == out_ && x.rows() == in_ && x.cols() == dy.cols());
  if (WantParamGrads(mode)) {
    MatrixMap<T> dw = p->grad(w_);
    MatrixMap<T> db = p->grad(b_);
    dw.noalias() += dy * x.transpose();  // dL/dW = dy x^T
    db.col(0).noalias() += dy.rowwise().sum();
  }
  if (WantInputGrad(mode)) {
    CEMRRL_CHECK(dx != nullptr);
    const ConstMatrixMap<T> w = std::as_const(*p).value(w_);
    dx->resize(in_, dy.cols());
    dx->noalias() = w.transpose() * dy;  // dL/dx = W^T dy
  }
}

template class Linear<float>;
template class Linear<double>;
template void OrthogonalFill<float>(double, Rng*, MatrixMap<float>);
template void OrthogonalFill<double>(double, Rng*, MatrixMap<double>);

}  // namespace cemrrl::nn
