// Element-wise activations. Backward uses only the forward OUTPUT y (ReLU/LeakyReLU: the
// sign of y equals the sign of x; tanh: 1 - y^2), so forward may run in place (y == x).
#pragma once

#include <string_view>

#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

enum class Activation { kIdentity, kRelu, kLeakyRelu, kTanh };

inline constexpr double kLeakyReluSlope = 0.01;  // PyTorch's default negative slope

// "Identity", "ReLU", "LeakyReLU", "Tanh" (used in fingerprints and logs).
std::string_view ActivationName(Activation act);

// *y = act(x); y may alias x (in-place), else it is resized.
template <typename T>
void ActivationForward(Activation act, const In<T>& x, Matrix<T>* y);
// In-place variant: x <- act(x).
template <typename T>
void ActivationForwardInPlace(Activation act, Matrix<T>* x);

// *dx = dy * act'(.) computed from the forward output y; dx may alias dy.
template <typename T>
void ActivationBackward(Activation act, const In<T>& y, const In<T>& dy,
                        Matrix<T>* dx);
// In-place variant: d <- d * act'(.) from y.
template <typename T>
void ActivationBackwardInPlace(Activation act, const In<T>& y, Matrix<T>* d);

}  // namespace cemrrl::nn
