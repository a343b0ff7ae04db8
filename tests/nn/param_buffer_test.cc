#include "cemrrl/nn/param_buffer.h"

#include <gtest/gtest.h>

#include <vector>

#include "cemrrl/nn/mlp.h"

namespace cemrrl::nn {
namespace {

struct Net {
  ParamLayout layout;
  Mlp<float> mlp;
  ParamBuffer<float> p;
  Net(MlpConfig config, uint64_t seed, const std::string& prefix = "net") {
    mlp = Mlp<float>(&layout, prefix, std::move(config));
    p = ParamBuffer<float>(layout);
    Rng rng(seed);
    mlp.InitDefault(&p, &rng);
  }
};

MlpConfig Cfg(std::vector<int> sizes, Activation act = Activation::kRelu, bool ln = false) {
  return MlpConfig{std::move(sizes), act, ln};
}

TEST(ParamBufferTest, LayoutIsContiguousAndNamed) {
  Net net(Cfg({3, 4, 2}, Activation::kRelu, true), 1);
  const ParamLayout& l = net.p.layout();
  // l0.weight 4x3, l0.bias 4, ln0.gain 4, ln0.bias 4, l1.weight 2x4, l1.bias 2
  ASSERT_EQ(l.specs().size(), 6u);
  EXPECT_EQ(l.size(), 12 + 4 + 4 + 4 + 8 + 2);
  int64_t offset = 0;
  for (const ParamSpec& s : l.specs()) {
    EXPECT_EQ(s.offset, offset) << s.name;
    offset += s.size();
  }
  EXPECT_EQ(l.Find("net.ln0.gain"), 2);
  EXPECT_EQ(l.spec(2).kind, "LayerNorm");
  EXPECT_EQ(l.Find("nope"), -1);
  // A view aliases the flat buffer.
  net.p.value(4)(1, 3) = 42.0f;
  EXPECT_EQ(net.p.values()(l.spec(4).offset + 3 * 2 + 1), 42.0f);
}

TEST(ParamBufferTest, FingerprintRejectsDifferentArchitectures) {
  const uint64_t base = Net(Cfg({5, 8, 2}), 1).p.fingerprint();
  EXPECT_EQ(Net(Cfg({5, 8, 2}), 99).p.fingerprint(), base);  // values don't matter
  const uint64_t others[] = {
      Net(Cfg({5, 9, 2}), 1).p.fingerprint(),                          // shape
      Net(Cfg({5, 8, 8, 2}), 1).p.fingerprint(),                       // depth
      Net(Cfg({5, 8, 2}, Activation::kTanh), 1).p.fingerprint(),       // activation
      Net(Cfg({5, 8, 2}, Activation::kRelu, true), 1).p.fingerprint(), // LayerNorm
      Net(Cfg({5, 8, 2}), 1, "other").p.fingerprint(),                 // names
  };
  for (const uint64_t fp : others) EXPECT_NE(fp, base);
  EXPECT_TRUE(CheckFingerprint(base, base, "weights").ok());
  const Status s = CheckFingerprint(base, others[0], "actor 1 weights");
  EXPECT_EQ(s.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("actor 1 weights"), std::string::npos);
}

TEST(ParamBufferTest, LoadValuesChecksFingerprintAndSize) {
  Net a(Cfg({4, 6, 2}), 1), b(Cfg({4, 6, 2}), 2), c(Cfg({4, 7, 2}), 3);
  const std::vector<float> flat(a.p.values().data(), a.p.values().data() + a.p.size());
  EXPECT_FALSE(c.p.LoadValues(flat, a.p.fingerprint()).ok());
  EXPECT_FALSE(b.p.LoadValues(std::span<const float>(flat).first(5), a.p.fingerprint()).ok());
  EXPECT_NE(b.p.values(), a.p.values());
  ASSERT_TRUE(b.p.LoadValues(flat, a.p.fingerprint()).ok());
  EXPECT_EQ(b.p.values(), a.p.values());
}

TEST(ParamBufferTest, SameSeedSameParametersDifferentSeedDifferent) {
  const MlpConfig cfg = Cfg({57, 128, 16}, Activation::kLeakyRelu, true);
  EXPECT_EQ(Net(cfg, 7).p.values(), Net(cfg, 7).p.values());
  EXPECT_NE(Net(cfg, 7).p.values(), Net(cfg, 8).p.values());
}

TEST(ParamBufferTest, PolyakUpdateAndCopy) {
  Net online(Cfg({3, 4, 1}), 1), target(Cfg({3, 4, 1}), 2);
  const Vector<float> t0 = target.p.values();
  PolyakUpdate(online.p, 0.005, &target.p);
  const Vector<float> expected = 0.005f * online.p.values() + 0.995f * t0;
  EXPECT_LT((target.p.values() - expected).cwiseAbs().maxCoeff(), 1e-7f);
  PolyakUpdate(online.p, 1.0, &target.p);
  EXPECT_EQ(target.p.values(), online.p.values());
  Net copy(Cfg({3, 4, 1}), 3);
  copy.p.CopyValuesFrom(online.p);
  EXPECT_EQ(copy.p.values(), online.p.values());
  // A copied buffer is independent of the original (views are rebuilt per access).
  ParamBuffer<float> clone = online.p;
  clone.value(0)(0, 0) += 1.0f;
  EXPECT_NE(clone.values()(0), online.p.values()(0));
}

}  // namespace
}  // namespace cemrrl::nn
