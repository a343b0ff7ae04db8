#include "cemrrl/nn/squashed_gaussian.h"

#include <cmath>
#include <numbers>

#include "cemrrl/base/check.h"

namespace cemrrl::nn {
namespace {

// softplus(x) = log(1 + e^x), stable for large |x|.
template <typename T>
T Softplus(T x) {
  return std::max(x, T(0)) + std::log1p(std::exp(-std::abs(x)));
}

// log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)).
template <typename T>
T LogOneMinusTanhSq(T u) {
  return T(2) * (static_cast<T>(std::numbers::ln2) - u - Softplus(T(-2) * u));
}

template <typename T>
void SplitTrunk(const In<T>& trunk, SquashedGaussianCache<T>* c) {
  CEMRRL_CHECK_MSG(trunk.rows() % 2 == 0, "policy trunk has %d rows, expected 2A",
                   static_cast<int>(trunk.rows()));
  const Eigen::Index a = trunk.rows() / 2;
  const T lo = static_cast<T>(kLogStdMin);
  const T hi = static_cast<T>(kLogStdMax);
  c->mu = trunk.topRows(a);
  c->log_std = trunk.bottomRows(a).cwiseMax(lo).cwiseMin(hi);
  c->in_range = (trunk.bottomRows(a).array() >= lo && trunk.bottomRows(a).array() <= hi)
                    .template cast<T>()
                    .matrix();
  c->std = c->log_std.array().exp().matrix();
}

}  // namespace

template <typename T>
void FillStandardNormal(Rng* rng, Matrix<T>* eps) {
  for (Eigen::Index j = 0; j < eps->cols(); ++j) {
    for (Eigen::Index i = 0; i < eps->rows(); ++i) (*eps)(i, j) = static_cast<T>(rng->Normal());
  }
}

template <typename T>
void SquashedGaussianSample(const In<T>& trunk, const In<T>& eps,
                            SquashedGaussianCache<T>* c) {
  SplitTrunk<T>(trunk, c);
  CEMRRL_CHECK(eps.rows() == c->mu.rows() && eps.cols() == c->mu.cols());
  c->eps = eps;
  // u = mu + sigma * eps; a = tanh(u)
  c->u = (c->mu.array() + c->std.array() * c->eps.array()).matrix();
  c->action = c->u.array().tanh().matrix();
  const T half_log_2pi = static_cast<T>(0.5 * std::log(2.0 * std::numbers::pi));
  c->log_prob.resize(c->mu.cols());
  for (Eigen::Index j = 0; j < c->mu.cols(); ++j) {
    T lp = 0;
    for (Eigen::Index i = 0; i < c->mu.rows(); ++i) {
      // log N(u; mu, sigma) - log(1 - tanh(u)^2)
      lp += T(-0.5) * c->eps(i, j) * c->eps(i, j) - c->log_std(i, j) - half_log_2pi -
            LogOneMinusTanhSq(c->u(i, j));
    }
    c->log_prob(j) = lp;
  }
}

template <typename T>
void SquashedGaussianBackward(const SquashedGaussianCache<T>& c, const In<T>& d_action,
                              const RowIn<T>& d_log_prob,
                              Matrix<T>* d_trunk) {
  const Eigen::Index a = c.mu.rows();
  const Eigen::Index n = c.mu.cols();
  const bool has_da = d_action.size() > 0;
  const bool has_dlp = d_log_prob.size() > 0;
  CEMRRL_CHECK(!has_da || (d_action.rows() == a && d_action.cols() == n));
  CEMRRL_CHECK(!has_dlp || d_log_prob.cols() == n);
  d_trunk->resize(2 * a, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const T dlp = has_dlp ? d_log_prob(j) : T(0);
    for (Eigen::Index i = 0; i < a; ++i) {
      const T act = c.action(i, j);
      // dL/du = dL/da (1 - a^2) + dL/dlogpi * 2 tanh(u)   (d/du of -log(1 - tanh^2 u))
      T du = dlp * T(2) * act;
      if (has_da) du += d_action(i, j) * (T(1) - act * act);
      (*d_trunk)(i, j) = du;  // du/dmu = 1
      // du/dlog sigma = sigma eps; d logpi/dlog sigma (eps fixed) = -1
      (*d_trunk)(a + i, j) = c.in_range(i, j) * (du * c.std(i, j) * c.eps(i, j) - dlp);
    }
  }
}

template <typename T>
void SquashedGaussianMode(const In<T>& trunk, Matrix<T>* action) {
  CEMRRL_CHECK(trunk.rows() % 2 == 0);
  *action = trunk.topRows(trunk.rows() / 2).array().tanh().matrix();
}

template <typename T>
void SquashedGaussianLogProb(const In<T>& trunk, const In<T>& u,
                             RowVector<T>* log_prob, Matrix<T>* d_trunk) {
  SquashedGaussianCache<T> c;
  SplitTrunk<T>(trunk, &c);
  const Eigen::Index a = c.mu.rows();
  const Eigen::Index n = c.mu.cols();
  CEMRRL_CHECK(u.rows() == a && u.cols() == n);
  const T half_log_2pi = static_cast<T>(0.5 * std::log(2.0 * std::numbers::pi));
  log_prob->resize(n);
  if (d_trunk != nullptr) d_trunk->resize(2 * a, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    T lp = 0;
    for (Eigen::Index i = 0; i < a; ++i) {
      const T z = (u(i, j) - c.mu(i, j)) / c.std(i, j);
      lp += T(-0.5) * z * z - c.log_std(i, j) - half_log_2pi - LogOneMinusTanhSq(u(i, j));
      if (d_trunk != nullptr) {
        (*d_trunk)(i, j) = z / c.std(i, j);                       // d/dmu
        (*d_trunk)(a + i, j) = c.in_range(i, j) * (z * z - T(1));  // d/dlog sigma
      }
    }
    (*log_prob)(j) = lp;
  }
}

#define CEMRRL_NN_INSTANTIATE(T)                                                           \
  template void FillStandardNormal<T>(Rng*, Matrix<T>*);                                   \
  template void SquashedGaussianSample<T>(const In<T>&, const In<T>&, \
                                          SquashedGaussianCache<T>*);                      \
  template void SquashedGaussianBackward<T>(const SquashedGaussianCache<T>&,               \
                                            const In<T>&,                      \
                                            const RowIn<T>&, Matrix<T>*); \
  template void SquashedGaussianMode<T>(const In<T>&, Matrix<T>*);             \
  template void SquashedGaussianLogProb<T>(const In<T>&, const In<T>&, \
                                           RowVector<T>*, Matrix<T>*);
CEMRRL_NN_INSTANTIATE(float)
CEMRRL_NN_INSTANTIATE(double)
#undef CEMRRL_NN_INSTANTIATE

}  // namespace cemrrl::nn
