#include "cemrrl/nn/activation.h"

#include "cemrrl/base/check.h"

namespace cemrrl::nn {

std::string_view ActivationName(Activation act) {
  switch (act) {
    case Activation::kIdentity: return "Identity";
    case Activation::kRelu: return "ReLU";
    case Activation::kLeakyRelu: return "LeakyReLU";
    case Activation::kTanh: return "Tanh";
  }
  return "Unknown";
}

template <typename T>
void ActivationForwardInPlace(Activation act, Matrix<T>* x) {
  const T slope = static_cast<T>(kLeakyReluSlope);
  switch (act) {
    case Activation::kIdentity: return;
    case Activation::kRelu: *x = x->cwiseMax(T(0)); return;
    // max(x, slope*x) == LeakyReLU for 0 < slope < 1, branch-free.
    case Activation::kLeakyRelu: *x = x->array().max(slope * x->array()).matrix(); return;
    case Activation::kTanh: *x = x->array().tanh().matrix(); return;
  }
}

template <typename T>
void ActivationForward(Activation act, const In<T>& x, Matrix<T>* y) {
  if (y->data() != x.data()) *y = x;
  ActivationForwardInPlace(act, y);
}

template <typename T>
void ActivationBackwardInPlace(Activation act, const In<T>& y, Matrix<T>* d) {
  CEMRRL_CHECK(y.rows() == d->rows() && y.cols() == d->cols());
  const T slope = static_cast<T>(kLeakyReluSlope);
  switch (act) {
    case Activation::kIdentity: return;
    case Activation::kRelu:
      *d = (y.array() > T(0)).select(d->array(), T(0)).matrix();
      return;
    case Activation::kLeakyRelu:
      *d = (y.array() > T(0)).select(d->array(), slope * d->array()).matrix();
      return;
    case Activation::kTanh:  // d tanh = 1 - y^2
      *d = (d->array() * (T(1) - y.array().square())).matrix();
      return;
  }
}

template <typename T>
void ActivationBackward(Activation act, const In<T>& y, const In<T>& dy,
                        Matrix<T>* dx) {
  if (dx->data() != dy.data()) *dx = dy;
  ActivationBackwardInPlace(act, y, dx);
}

#define CEMRRL_NN_INSTANTIATE(T)                                                           \
  template void ActivationForwardInPlace<T>(Activation, Matrix<T>*);                       \
  template void ActivationForward<T>(Activation, const In<T>&, Matrix<T>*);    \
  template void ActivationBackwardInPlace<T>(Activation, const In<T>&,         \
                                             Matrix<T>*);                                  \
  template void ActivationBackward<T>(Activation, const In<T>&,                \
                                      const In<T>&, Matrix<T>*);
CEMRRL_NN_INSTANTIATE(float)
CEMRRL_NN_INSTANTIATE(double)
#undef CEMRRL_NN_INSTANTIATE

}  // namespace cemrrl::nn
