// Finite-difference helpers for the nn gradient tests (double precision).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "cemrrl/base/rng.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn::testing {

using MatD = Matrix<double>;

// An observation of n entries, uniform in [-1, 1].
inline std::vector<float> RandomObs(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> obs(n);
  for (float& x : obs) x = static_cast<float>(rng.Uniform(-1, 1));
  return obs;
}

// Central differences of f() w.r.t. the n doubles at x (each perturbed and restored).
inline Eigen::VectorXd NumericGrad(const std::function<double()>& f, double* x, Eigen::Index n,
                                   double h = 1e-6) {
  Eigen::VectorXd g(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double keep = x[i];
    x[i] = keep + h;
    const double up = f();
    x[i] = keep - h;
    const double down = f();
    x[i] = keep;
    g(i) = (up - down) / (2 * h);
  }
  return g;
}

// max_i |a_i - b_i| / max(1, |a_i|, |b_i|).
inline double MaxRelError(const Eigen::Ref<const Eigen::VectorXd>& a,
                          const Eigen::Ref<const Eigen::VectorXd>& b) {
  double worst = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double scale = std::max({1.0, std::abs(a(i)), std::abs(b(i))});
    worst = std::max(worst, std::abs(a(i) - b(i)) / scale);
  }
  return worst;
}

inline MatD RandomMatrix(Rng* rng, Eigen::Index rows, Eigen::Index cols, double scale = 1.0) {
  MatD m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * rng->Normal();
  }
  return m;
}

// Flattened view of a matrix as a vector (col-major order).
inline Eigen::Map<const Eigen::VectorXd> Flat(const MatD& m) {
  return Eigen::Map<const Eigen::VectorXd>(m.data(), m.size());
}

inline constexpr double kGradTol = 1e-6;

}  // namespace cemrrl::nn::testing
