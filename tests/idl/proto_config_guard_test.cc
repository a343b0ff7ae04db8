// Config inputs that used to get through: inf / nan in any float field (trained on NaN) and
// replay capacities the host cannot hold (std::bad_alloc when the learner started). Both are
// refused at load time in one line naming the field.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"

namespace cemrrl::idl {
namespace {

namespace pb = google::protobuf;

std::string SmokePath() { return std::string(CEMRRL_SOURCE_DIR) + "/deploy/configs/smoke.pbtxt"; }

bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// Dotted paths of every singular float / double field reachable from RunConfig.
void FloatPaths(const pb::Descriptor* d, const std::string& prefix, std::vector<std::string>* out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const std::string path = prefix.empty() ? f->name() : prefix + "." + f->name();
    if (f->is_repeated()) continue;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      FloatPaths(f->message_type(), path, out);
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE ||
               f->cpp_type() == pb::FieldDescriptor::CPPTYPE_FLOAT) {
      out->push_back(path);
    }
  }
}

std::string LoadError(const std::vector<std::string>& overrides) {
  const Result<RunConfig> c = LoadConfig(SmokePath(), overrides);
  return c.ok() ? std::string() : c.status().message();
}

// The schema's own list, so a float field added later is covered without editing this test.
TEST(ProtoConfigGuard, EveryFloatFieldRefusesInfAndNanNamingIt) {
  std::vector<std::string> paths;
  FloatPaths(RunConfig::descriptor(), "", &paths);
  ASSERT_GE(paths.size(), 20u);  // sac, intrinsic, step_size, networks, imitation, ...
  for (const std::string& path : paths) {
    for (const char* bad : {"inf", "-inf", "nan"}) {
      const std::string err = LoadError({path + "=" + bad});
      ASSERT_FALSE(err.empty()) << path << "=" << bad << " was accepted";
      EXPECT_TRUE(Contains(err, "field " + path + ": must be finite")) << err;
      EXPECT_TRUE(Contains(err, "(--set " + path + ")")) << err;
      EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    }
  }
  EXPECT_TRUE(LoadError({"step_size.base=1e-3"}).empty());  // a finite value still loads
}

TEST(ProtoConfigGuard, NonFiniteInAFileIsLocated) {
  const Result<RunConfig> c =
      ParseConfig("run_id: \"x\"\nstep_size {\n  base: inf\n}\n", "cfg.pbtxt");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(c.status().message(), "cfg.pbtxt:3:3: field step_size.base: must be finite, got inf");
  const Result<RunConfig> nan = ParseConfig("sac { gamma: nan }", "g.pbtxt");
  ASSERT_FALSE(nan.ok());
  // The finite rule comes first: not the misleading "must be in (0, 1), got nan".
  EXPECT_TRUE(Contains(nan.status().message(), "field sac.gamma: must be finite, got nan"))
      << nan.status().message();
}

TEST(ProtoConfigGuard, ValidateConfigAlsoRefusesNonFinite) {
  Result<RunConfig> c = LoadConfig(SmokePath());
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(ValidateConfig(*c, "ckpt").ok());
  c->mutable_imitation()->set_weight(std::numeric_limits<double>::infinity());
  const Status st = ValidateConfig(*c, "ckpt (embedded config)");
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Contains(st.message(), "field imitation.weight: must be finite, got inf"))
      << st.message();
}

TEST(ProtoConfigGuard, AReplayThatCannotFitInMemoryIsRefusedNamingTheField) {
  // 1e12 transitions of > 600 bytes: petabytes, beyond any host's MemAvailable.
  const std::string sac = LoadError({"sac.replay_capacity=1000000000000"});
  ASSERT_FALSE(sac.empty()) << "accepted";
  EXPECT_TRUE(Contains(sac, "(--set sac.replay_capacity): field sac.replay_capacity: the replay "
                            "memory estimate")) << sac;
  EXPECT_TRUE(Contains(sac, "MemAvailable in /proc/meminfo")) << sac;
  EXPECT_TRUE(Contains(sac, "intrinsic.replay_capacity adds")) << sac;  // smoke: 2000 more
  EXPECT_TRUE(Contains(sac, "got 1000000000000")) << sac;
  EXPECT_EQ(sac.find('\n'), std::string::npos) << sac;

  const std::string intr = LoadError({"intrinsic.replay_capacity=1000000000000"});
  EXPECT_TRUE(Contains(intr, "field intrinsic.replay_capacity: the replay memory estimate")) << intr;
  // MR-SAC has no intrinsic replay: its capacity costs nothing and is not refused.
  EXPECT_TRUE(LoadError({"algorithm=MR_SAC", "intrinsic.replay_capacity=1000000000000"}).empty());
  EXPECT_FALSE(LoadError({"algorithm=MR_SAC", "sac.replay_capacity=1000000000000"}).empty());
  // The largest int64 does not overflow the estimate into a small number.
  EXPECT_FALSE(LoadError({"sac.replay_capacity=9223372036854775807"}).empty());
  // Sizes a host holds still load (smoke: 2000 + 2000; the paper's 200000 + 200000 ~ 1 GB).
  EXPECT_TRUE(LoadError({}).empty());
  EXPECT_TRUE(LoadError({"sac.replay_capacity=200000", "intrinsic.replay_capacity=200000"}).empty());
}

}  // namespace
}  // namespace cemrrl::idl
