#include "cemrrl/nn/linear.h"

#include <gtest/gtest.h>

#include <cmath>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;

struct LinearFixture {
  ParamLayout layout;
  Linear<double> lin;
  ParamBuffer<double> p;
  LinearFixture(int in, int out, uint64_t seed) {
    lin = Linear<double>(&layout, "fc", in, out);
    p = ParamBuffer<double>(layout);
    Rng rng(seed);
    lin.InitDefault(&p, &rng);
  }
};

TEST(LinearTest, ForwardIsAffine) {
  LinearFixture f(3, 2, 1);
  Rng rng(2);
  const MatD x = testing::RandomMatrix(&rng, 3, 4);
  MatD y;
  f.lin.Forward(f.p, x, &y);
  const MatD expected = (f.p.value(f.lin.weight_index()) * x).colwise() +
                        f.p.value(f.lin.bias_index()).col(0);
  EXPECT_LT((y - expected).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_EQ(y.rows(), 2);
  ASSERT_EQ(y.cols(), 4);
}

TEST(LinearTest, GradientsMatchFiniteDifferences) {
  LinearFixture f(5, 4, 3);
  Rng rng(4);
  MatD x = testing::RandomMatrix(&rng, 5, 7);
  const MatD r = testing::RandomMatrix(&rng, 4, 7);  // L = sum(r .* y)
  auto loss = [&]() {
    MatD y;
    f.lin.Forward(f.p, x, &y);
    return (y.array() * r.array()).sum();
  };
  MatD dx;
  f.lin.Backward(&f.p, x, r, &dx);
  const Eigen::VectorXd num_p = testing::NumericGrad(loss, f.p.values().data(), f.p.size());
  EXPECT_LT(testing::MaxRelError(f.p.grads(), num_p), testing::kGradTol);
  const Eigen::VectorXd num_x = testing::NumericGrad(loss, x.data(), x.size());
  EXPECT_LT(testing::MaxRelError(testing::Flat(dx), num_x), testing::kGradTol);
}

TEST(LinearTest, BackwardAccumulatesAndRespectsGradMode) {
  LinearFixture f(3, 2, 5);
  Rng rng(6);
  const MatD x = testing::RandomMatrix(&rng, 3, 4);
  const MatD dy = testing::RandomMatrix(&rng, 2, 4);
  MatD dx;
  f.lin.Backward(&f.p, x, dy, &dx, GradMode::kParamsOnly);
  const Eigen::VectorXd once = f.p.grads();
  EXPECT_GT(once.norm(), 0);
  EXPECT_EQ(dx.size(), 0);  // untouched
  f.lin.Backward(&f.p, x, dy, &dx, GradMode::kParamsAndInput);
  EXPECT_LT((f.p.grads() - 2 * once).norm(), 1e-12);
  f.lin.Backward(&f.p, x, dy, &dx, GradMode::kInputOnly);
  EXPECT_LT((f.p.grads() - 2 * once).norm(), 1e-12);
  EXPECT_EQ(dx.rows(), 3);
}

TEST(LinearTest, DefaultInitWithinPyTorchBound) {
  LinearFixture f(16, 32, 7);
  const double bound = 1.0 / std::sqrt(16.0);
  EXPECT_LE(f.p.values().cwiseAbs().maxCoeff(), bound);
  // Not degenerate: spread close to the uniform's std bound/sqrt(3).
  const double rms = std::sqrt(f.p.values().squaredNorm() / f.p.size());
  EXPECT_NEAR(rms, bound / std::sqrt(3.0), 0.2 * bound);
}

TEST(LinearTest, OrthogonalInitTallAndWide) {
  for (const auto& [in, out] : {std::pair{8, 20}, std::pair{20, 8}, std::pair{12, 12}}) {
    LinearFixture f(in, out, 11);
    Rng rng(12);
    const double gain = std::sqrt(2.0);
    f.lin.InitOrthogonal(&f.p, gain, &rng);
    const MatD w = f.p.value(f.lin.weight_index());
    // out >= in: W^T W = gain^2 I; out < in: W W^T = gain^2 I.
    const MatD gram = out >= in ? MatD(w.transpose() * w) : MatD(w * w.transpose());
    const MatD target = gain * gain * MatD::Identity(gram.rows(), gram.cols());
    EXPECT_LT((gram - target).cwiseAbs().maxCoeff(), 1e-10) << in << "x" << out;
    EXPECT_EQ(f.p.value(f.lin.bias_index()).norm(), 0.0);
  }
}

TEST(LinearTest, FloatMatchesDoubleForSameSeed) {
  // Init draws in double and casts, so float and double nets from one seed agree.
  ParamLayout layout_f, layout_d;
  Linear<float> lf(&layout_f, "fc", 6, 3);
  Linear<double> ld(&layout_d, "fc", 6, 3);
  ParamBuffer<float> pf(layout_f);
  ParamBuffer<double> pd(layout_d);
  EXPECT_EQ(pf.fingerprint(), pd.fingerprint());
  Rng r1(9), r2(9);
  lf.InitDefault(&pf, &r1);
  ld.InitDefault(&pd, &r2);
  for (int64_t i = 0; i < pd.size(); ++i) EXPECT_NEAR(pf.values()(i), pd.values()(i), 1e-7);
}

}  // namespace
}  // namespace cemrrl::nn
