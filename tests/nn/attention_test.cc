// Attention encoder of the -Att variants (docs/behaviour.md §5.7): gradient checks against
// central finite differences, permutation invariance, changing row counts with one cache,
// seeding.
#include "cemrrl/nn/attention.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>
#include <vector>

namespace cemrrl::nn {
namespace {

template <typename T>
struct Net {
  ParamLayout layout;
  AttentionEncoder<T> encoder;
  ParamBuffer<T> params;
};

template <typename T>
Net<T> MakeNet(AttentionShape shape, uint64_t seed) {
  Net<T> net;
  net.encoder = AttentionEncoder<T>(&net.layout, "enc", shape);
  net.params = ParamBuffer<T>(net.layout);
  Rng rng(seed);
  net.encoder.Init(&net.params, &rng);
  return net;
}

// A small encoder with the same structure (4 heads, FFN wider than d) so every scalar
// parameter can be checked by finite differences quickly.
AttentionShape SmallShape() { return {.in_dim = 10, .model_dim = 8, .heads = 4, .ffn_dim = 16}; }

Matrix<double> RandomMatrix(int rows, int cols, uint64_t seed) {
  Rng rng(seed);
  Matrix<double> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.Normal();
  return m;
}

// L = Σ w ⊙ y, so dL/dy = w.
double Loss(const Net<double>& net, const Matrix<double>& x, int rows, const Matrix<double>& w) {
  AttentionCache<double> cache;
  Matrix<double> y;
  net.encoder.Forward(net.params, x, rows, &y, &cache);
  return y.cwiseProduct(w).sum();
}

void ExpectClose(double numeric, double analytic, const char* what, Eigen::Index i) {
  EXPECT_NEAR(numeric, analytic, 1e-7 + 1e-5 * std::max(std::abs(numeric), std::abs(analytic)))
      << what << " entry " << i;
}

struct Gradients {
  Vector<double> params;
  Matrix<double> input;
};

Gradients Analytic(Net<double>* net, const Matrix<double>& x, int rows, const Matrix<double>& w) {
  AttentionCache<double> cache;
  Matrix<double> y;
  net->encoder.Forward(net->params, x, rows, &y, &cache);
  net->params.ZeroGrad();
  Gradients g;
  net->encoder.Backward(&net->params, &cache, w, &g.input);
  g.params = net->params.grads();
  return g;
}

// Every scalar parameter and every input entry of the small encoder.
void CheckEveryEntry(int rows) {
  const int batch = 2;
  Net<double> net = MakeNet<double>(SmallShape(), 11);
  const Matrix<double> x = RandomMatrix(10, batch * rows, 21 + rows);
  const Matrix<double> w = RandomMatrix(8, batch, 31 + rows);
  const Gradients g = Analytic(&net, x, rows, w);
  const double eps = 1e-6;
  Vector<double>& theta = net.params.values();
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    const double keep = theta(i);
    theta(i) = keep + eps;
    const double up = Loss(net, x, rows, w);
    theta(i) = keep - eps;
    const double down = Loss(net, x, rows, w);
    theta(i) = keep;
    ExpectClose((up - down) / (2 * eps), g.params(i), "parameter", i);
  }
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Matrix<double> xp = x, xm = x;
    xp.data()[i] += eps;
    xm.data()[i] -= eps;
    ExpectClose((Loss(net, xp, rows, w) - Loss(net, xm, rows, w)) / (2 * eps), g.input.data()[i],
                "input", i);
  }
}

TEST(AttentionEncoder, GradientEveryEntrySmallR3) { CheckEveryEntry(3); }
TEST(AttentionEncoder, GradientEveryEntrySmallR7) { CheckEveryEntry(7); }

// Default size (d 64, 4 heads, FFN 256): per parameter block a random-direction derivative
// plus a few single entries, and every input entry.
void CheckSpecSize(int rows) {
  const int batch = 2;
  Net<double> net = MakeNet<double>(AttentionShape{}, 12);
  const Matrix<double> x = RandomMatrix(10, batch * rows, 41 + rows);
  const Matrix<double> w = RandomMatrix(64, batch, 51 + rows);
  const Gradients g = Analytic(&net, x, rows, w);
  const double eps = 1e-6;
  Rng rng(61);
  Vector<double>& theta = net.params.values();
  for (const ParamSpec& spec : net.layout.specs()) {
    Vector<double> dir = Vector<double>::Zero(theta.size());
    for (int64_t k = 0; k < spec.size(); ++k) dir(spec.offset + k) = rng.Normal();
    const Vector<double> keep = theta;
    theta = keep + eps * dir;
    const double up = Loss(net, x, rows, w);
    theta = keep - eps * dir;
    const double down = Loss(net, x, rows, w);
    theta = keep;
    EXPECT_NEAR((up - down) / (2 * eps), g.params.dot(dir), 1e-6) << spec.name;
    for (int k = 0; k < 4; ++k) {
      const int64_t i = spec.offset + static_cast<int64_t>(rng.UniformInt(spec.size()));
      theta(i) = keep(i) + eps;
      const double up_i = Loss(net, x, rows, w);
      theta(i) = keep(i) - eps;
      const double down_i = Loss(net, x, rows, w);
      theta(i) = keep(i);
      ExpectClose((up_i - down_i) / (2 * eps), g.params(i), spec.name.c_str(), i);
    }
  }
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Matrix<double> xp = x, xm = x;
    xp.data()[i] += eps;
    xm.data()[i] -= eps;
    ExpectClose((Loss(net, xp, rows, w) - Loss(net, xm, rows, w)) / (2 * eps), g.input.data()[i],
                "input", i);
  }
}

TEST(AttentionEncoder, GradientSpecSizeR3) { CheckSpecSize(3); }
TEST(AttentionEncoder, GradientSpecSizeR7) { CheckSpecSize(7); }

TEST(AttentionEncoder, GradModesComputeOnlyWhatIsAsked) {
  Net<double> net = MakeNet<double>(SmallShape(), 3);
  const Matrix<double> x = RandomMatrix(10, 2 * 5, 4);
  const Matrix<double> w = RandomMatrix(8, 2, 5);
  const Gradients full = Analytic(&net, x, 5, w);
  AttentionCache<double> cache;
  Matrix<double> y, dx;
  net.encoder.Forward(net.params, x, 5, &y, &cache);
  net.params.ZeroGrad();
  net.encoder.Backward(&net.params, &cache, w, &dx, GradMode::kInputOnly);
  EXPECT_EQ(net.params.grads().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((dx - full.input).cwiseAbs().maxCoeff(), 1e-12);
  // A second backward on the same forward (no new Forward call).
  net.encoder.Backward(&net.params, &cache, w, nullptr, GradMode::kParamsOnly);
  EXPECT_LT((net.params.grads() - full.params).cwiseAbs().maxCoeff(), 1e-12);
}

// Columns of sample b permuted among themselves.
Matrix<double> PermuteRows(const Matrix<double>& x, int rows, uint64_t seed) {
  Rng rng(seed);
  Matrix<double> out = x;
  for (Eigen::Index b = 0; b < x.cols() / rows; ++b) {
    std::vector<int> perm(rows);
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = rows - 1; i > 0; --i) std::swap(perm[i], perm[rng.UniformInt(i + 1)]);
    if (std::is_sorted(perm.begin(), perm.end())) std::swap(perm[0], perm[1]);
    for (int r = 0; r < rows; ++r) out.col(b * rows + r) = x.col(b * rows + perm[r]);
  }
  return out;
}

TEST(AttentionEncoder, PermutingRowsKeepsTheOutput) {
  const Net<double> net = MakeNet<double>(AttentionShape{}, 7);
  const int rows = 7;
  const Matrix<double> x = RandomMatrix(10, 3 * rows, 8);
  AttentionCache<double> cache;
  Matrix<double> y, y_perm, y_changed;
  net.encoder.Forward(net.params, x, rows, &y, &cache);
  net.encoder.Forward(net.params, PermuteRows(x, rows, 9), rows, &y_perm, &cache);
  EXPECT_LT((y - y_perm).cwiseAbs().maxCoeff(), 1e-12);
  // Not trivially constant: changing one row of sample 1 moves sample 1 only.
  Matrix<double> x_changed = x;
  x_changed.col(rows + 2).array() += 0.5;
  net.encoder.Forward(net.params, x_changed, rows, &y_changed, &cache);
  EXPECT_GT((y_changed.col(1) - y.col(1)).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ((y_changed.col(0) - y.col(0)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((y_changed.col(2) - y.col(2)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(AttentionEncoder, IdenticalRowsGiveTheSingleRowOutput) {
  // R copies of one row: softmax weights are uniform, every row's attention output is V,
  // so the mean over rows equals the R = 1 encoding of that row.
  const Net<double> net = MakeNet<double>(AttentionShape{}, 13);
  const Matrix<double> row = RandomMatrix(10, 1, 14);
  const Matrix<double> x = row.replicate(1, 5);
  AttentionCache<double> cache;
  Matrix<double> y1, y5;
  net.encoder.Forward(net.params, row, 1, &y1, &cache);
  net.encoder.Forward(net.params, x, 5, &y5, &cache);
  EXPECT_LT((y1 - y5).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(AttentionEncoder, RowCountCanChangeBetweenCallsWithOneCache) {
  Net<double> net = MakeNet<double>(AttentionShape{}, 15);
  AttentionCache<double> shared;
  const int batch = 4;
  int capacity = -1;
  int64_t allocated = -1;
  for (int rows : {11, 7, 9, 5, 7, 11}) {  // 2 robots + 9, 5, 7, 3 pedestrians
    const Matrix<double> x = RandomMatrix(10, batch * rows, 100 + rows);
    const Matrix<double> w = RandomMatrix(64, batch, 200 + rows);
    Matrix<double> y_shared, y_fresh, dx_shared;
    net.encoder.Forward(net.params, x, rows, &y_shared, &shared);
    net.params.ZeroGrad();
    net.encoder.Backward(&net.params, &shared, w, &dx_shared);
    const Vector<double> grads_shared = net.params.grads();
    if (capacity < 0) {
      capacity = shared.capacity();
      allocated = shared.allocated_scalars();
    }
    EXPECT_EQ(shared.capacity(), capacity) << "rows " << rows;
    EXPECT_EQ(shared.allocated_scalars(), allocated) << "reallocated at rows " << rows;
    const Gradients fresh = Analytic(&net, x, rows, w);
    AttentionCache<double> fresh_cache;
    net.encoder.Forward(net.params, x, rows, &y_fresh, &fresh_cache);
    ASSERT_EQ(y_shared.cols(), batch);
    // Equal up to summation order (reductions peel differently with buffer alignment).
    EXPECT_LT((y_shared - y_fresh).cwiseAbs().maxCoeff(), 1e-12) << "rows " << rows;
    EXPECT_LT((dx_shared - fresh.input).cwiseAbs().maxCoeff(), 1e-12) << "rows " << rows;
    EXPECT_LT((grads_shared - fresh.params).cwiseAbs().maxCoeff(), 1e-12) << "rows " << rows;
    // Samples are independent: sample 2 alone gives the same encoding.
    Matrix<double> y_one;
    net.encoder.Forward(net.params, x.middleCols(2 * rows, rows), rows, &y_one, &fresh_cache);
    EXPECT_LT((y_one.col(0) - y_shared.col(2)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(AttentionEncoder, CacheGrowsOnlyPastTheLargestShapeSeen) {
  const Net<float> net = MakeNet<float>(AttentionShape{}, 16);
  AttentionCache<float> cache;
  Matrix<float> y;
  const auto run = [&](int batch, int rows) {
    const Matrix<float> x = RandomMatrix(10, batch * rows, 300).cast<float>();
    net.encoder.Forward(net.params, x, rows, &y, &cache);
    EXPECT_EQ(y.cols(), batch);
    return cache.allocated_scalars();
  };
  const int64_t first = run(256, 5);  // 1280 columns, R = 5
  const int64_t longer = run(1, 11);  // R = 11 > 5: the softmax buffers grow
  EXPECT_GT(longer, first);
  const int64_t wider = run(256, 7);  // 1792 columns > 1280: the activations grow
  EXPECT_GT(wider, longer);
  EXPECT_EQ(cache.capacity(), 1792);
  // Every shape with B·R <= 1792 and R <= 11 now fits without reallocating.
  for (const auto& [batch, rows] : {std::pair{1, 7}, {256, 7}, {160, 11}, {1, 11}, {198, 9}}) {
    EXPECT_EQ(run(batch, rows), wider) << batch << " x " << rows;
  }
}

TEST(AttentionEncoder, SameSeedSameParameters) {
  const Net<float> a = MakeNet<float>(AttentionShape{}, 42);
  const Net<float> b = MakeNet<float>(AttentionShape{}, 42);
  const Net<float> c = MakeNet<float>(AttentionShape{}, 43);
  EXPECT_EQ(a.params.values(), b.params.values());
  EXPECT_NE(a.params.values(), c.params.values());
  EXPECT_EQ(a.params.fingerprint(), b.params.fingerprint());
  // 10·64 + 64 + 3·(64·64 + 64) + 2·64 + 64·256 + 256 + 256·64 + 64 + 2·64 parameters.
  EXPECT_EQ(a.params.size(), 50688);
  const Net<float> two_heads = MakeNet<float>({.heads = 2}, 42);
  EXPECT_EQ(two_heads.params.size(), a.params.size());
  EXPECT_NE(two_heads.params.fingerprint(), a.params.fingerprint());
}

TEST(AttentionEncoder, FloatMatchesDouble) {
  const Net<double> net_d = MakeNet<double>(AttentionShape{}, 17);
  const Net<float> net_f = MakeNet<float>(AttentionShape{}, 17);
  const Matrix<double> x = RandomMatrix(10, 2 * 7, 18);
  AttentionCache<double> cache_d;
  AttentionCache<float> cache_f;
  Matrix<double> y_d;
  Matrix<float> y_f;
  net_d.encoder.Forward(net_d.params, x, 7, &y_d, &cache_d);
  net_f.encoder.Forward(net_f.params, x.cast<float>(), 7, &y_f, &cache_f);
  EXPECT_LT((y_f.cast<double>() - y_d).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT(y_d.cwiseAbs().maxCoeff(), 1e-2);
}

}  // namespace
}  // namespace cemrrl::nn
