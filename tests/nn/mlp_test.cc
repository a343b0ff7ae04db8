#include "cemrrl/nn/mlp.h"

#include <gtest/gtest.h>

#include "grad_check.h"

namespace cemrrl::nn {
namespace {

using testing::MatD;

struct Net {
  ParamLayout layout;
  Mlp<double> mlp;
  ParamBuffer<double> p;
  Net(MlpConfig config, uint64_t seed) {
    mlp = Mlp<double>(&layout, "net", std::move(config));
    p = ParamBuffer<double>(layout);
    Rng rng(seed);
    mlp.InitDefault(&p, &rng);
  }
};

void CheckMlpGradients(Activation act, bool layer_norm) {
  Net net(MlpConfig{{7, 9, 8, 3}, act, layer_norm}, 1);
  Rng rng(2);
  // Perturb LayerNorm gains/biases away from 1/0 so their gradients are exercised.
  net.p.values() += 0.1 * testing::Flat(testing::RandomMatrix(&rng, net.p.size(), 1));
  MatD x = testing::RandomMatrix(&rng, 7, 5);
  const MatD r = testing::RandomMatrix(&rng, 3, 5);
  auto loss = [&]() {
    MlpCache<double> c;
    const MatD& y = net.mlp.Forward(net.p, x, &c);
    return (y.array() * r.array()).sum();
  };
  MlpCache<double> cache;
  net.mlp.Forward(net.p, x, &cache);
  MatD dx;
  net.mlp.Backward(&net.p, &cache, r, &dx);
  const Eigen::VectorXd num_p = testing::NumericGrad(loss, net.p.values().data(), net.p.size());
  EXPECT_LT(testing::MaxRelError(net.p.grads(), num_p), testing::kGradTol)
      << ActivationName(act) << " ln=" << layer_norm;
  const Eigen::VectorXd num_x = testing::NumericGrad(loss, x.data(), x.size());
  EXPECT_LT(testing::MaxRelError(testing::Flat(dx), num_x), testing::kGradTol);
}

TEST(MlpTest, GradientsReluNoLayerNorm) { CheckMlpGradients(Activation::kRelu, false); }
TEST(MlpTest, GradientsLeakyReluLayerNorm) { CheckMlpGradients(Activation::kLeakyRelu, true); }
TEST(MlpTest, GradientsTanhLayerNorm) { CheckMlpGradients(Activation::kTanh, true); }

TEST(MlpTest, SingleLayerIsLinear) {
  Net net(MlpConfig{{4, 2}, Activation::kRelu, true}, 3);
  EXPECT_EQ(net.mlp.num_linear(), 1);
  Rng rng(4);
  const MatD x = testing::RandomMatrix(&rng, 4, 3);
  MlpCache<double> cache;
  const MatD y = net.mlp.Forward(net.p, x, &cache);
  MatD expected;
  net.mlp.linear(0).Forward(net.p, x, &expected);
  EXPECT_LT((y - expected).norm(), 1e-14);  // no activation / LayerNorm on the output
}

TEST(MlpTest, GradModesSkipWhatTheySay) {
  Net net(MlpConfig{{5, 6, 2}, Activation::kRelu, false}, 5);
  Rng rng(6);
  const MatD x = testing::RandomMatrix(&rng, 5, 4);
  const MatD dy = testing::RandomMatrix(&rng, 2, 4);
  MlpCache<double> cache;
  net.mlp.Forward(net.p, x, &cache);
  MatD dx_full, dx_in;
  net.mlp.Backward(&net.p, &cache, dy, &dx_full, GradMode::kParamsAndInput);
  const Eigen::VectorXd g = net.p.grads();
  net.p.ZeroGrad();
  net.mlp.Backward(&net.p, &cache, dy, &dx_in, GradMode::kInputOnly);
  EXPECT_EQ(net.p.grads().norm(), 0.0);
  EXPECT_LT((dx_in - dx_full).norm(), 1e-14);
  net.mlp.Backward(&net.p, &cache, dy, nullptr, GradMode::kParamsOnly);
  EXPECT_LT((net.p.grads() - g).norm(), 1e-14);
}

TEST(MlpTest, FlopsCountLinearLayers) {
  Net net(MlpConfig{{57, 128, 16}, Activation::kLeakyRelu, true}, 7);
  EXPECT_DOUBLE_EQ(net.mlp.ForwardFlops(256), 2.0 * 256 * (57 * 128 + 128 * 16));
}

TEST(MlpTest, OrthogonalInitGains) {
  Net net(MlpConfig{{6, 10, 10, 3}, Activation::kRelu, false}, 8);
  Rng rng(9);
  net.mlp.InitOrthogonal(&net.p, &rng, 2.0, 0.5);
  const MatD w0 = net.p.value(net.mlp.linear(0).weight_index());
  EXPECT_LT((w0.transpose() * w0 - 4.0 * MatD::Identity(6, 6)).norm(), 1e-10);
  const MatD w2 = net.p.value(net.mlp.linear(2).weight_index());
  EXPECT_LT((w2 * w2.transpose() - 0.25 * MatD::Identity(3, 3)).norm(), 1e-10);
}

}  // namespace
}  // namespace cemrrl::nn
