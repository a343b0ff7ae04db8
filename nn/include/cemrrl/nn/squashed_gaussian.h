// Tanh-squashed diagonal Gaussian policy head (SAC). The trunk emits 2A rows per sample:
// rows [0, A) are mu, rows [A, 2A) are log sigma before clamping to [-20, 2].
//
// Sample (reparameterised, eps ~ N(0, I) given): u = mu + sigma * eps, a = tanh(u).
// Log-prob, numerically stable tanh correction (as in SpinningUp / CleanRL-style code):
//   log pi(a) = sum_j [ -eps_j^2 / 2 - log sigma_j - log(2 pi) / 2
//                       - 2 (log 2 - u_j - softplus(-2 u_j)) ]
// where 2(log 2 - u - softplus(-2u)) == log(1 - tanh(u)^2) exactly, without the 1e-6 fudge.
#pragma once

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

inline constexpr double kLogStdMin = -20.0;
inline constexpr double kLogStdMax = 2.0;

template <typename T>
struct SquashedGaussianCache {
  Matrix<T> mu;           // [A, batch]
  Matrix<T> log_std;      // [A, batch], clamped
  Matrix<T> std;          // [A, batch] exp(log_std)
  Matrix<T> in_range;     // [A, batch] 1 where log sigma was not clamped, else 0
  Matrix<T> eps;          // [A, batch] the noise used
  Matrix<T> u;            // [A, batch] pre-tanh sample
  Matrix<T> action;       // [A, batch] tanh(u), in (-1, 1)
  RowVector<T> log_prob;  // [1, batch] log pi(action), summed over the A dimensions
};

// Fills eps with independent standard normals from rng (column by column).
template <typename T>
void FillStandardNormal(Rng* rng, Matrix<T>* eps);

// Reparameterised sample and its log-prob from trunk [2A, batch] and eps [A, batch].
template <typename T>
void SquashedGaussianSample(const In<T>& trunk, const In<T>& eps,
                            SquashedGaussianCache<T>* cache);

// Backward of a loss L(action, log_prob) through the sample path: given dL/d action [A, B]
// (e.g. -dQ/da from the critic) and dL/d log_prob [1, B], sets *d_trunk [2A, B] w.r.t. mu and
// the raw log sigma (zero where log sigma was clamped). Either input may be empty (size 0)
// to mean zero.
template <typename T>
void SquashedGaussianBackward(const SquashedGaussianCache<T>& cache,
                              const In<T>& d_action,
                              const RowIn<T>& d_log_prob,
                              Matrix<T>* d_trunk);

// Deterministic action tanh(mu) [A, batch] (evaluation, docs/behaviour.md §6).
template <typename T>
void SquashedGaussianMode(const In<T>& trunk, Matrix<T>* action);

// log pi of a given pre-tanh u [A, batch] (e.g. atanh of a stored action) under the trunk's
// (mu, sigma): *log_prob [1, batch]. If d_trunk is non-null also returns d log pi / d trunk
// (per sample, u held fixed; zero for clamped log sigma).
template <typename T>
void SquashedGaussianLogProb(const In<T>& trunk, const In<T>& u,
                             RowVector<T>* log_prob, Matrix<T>* d_trunk = nullptr);

}  // namespace cemrrl::nn
