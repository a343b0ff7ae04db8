// `cemrrl bench distributed --what push` on the smallest setup: every pushed version must be
// seen acting (a broken bench, e.g. actors that stop producing, reports fewer).
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "run_cemrrl.h"

namespace cemrrl {
namespace {

using testing::Cemrrl;
using testing::RunResult;

TEST(BenchCli, EveryPushReachesTheActors) {
  const auto dir = testing::TempDir("bench-push");
  const int domain = 100 + static_cast<int>((::getpid() * 7 + 11) % 120);
  const RunResult r = Cemrrl("bench distributed --what push --actors 2 --pushes 5 --domain " +
                                 std::to_string(domain) + " --config " + CEMRRL_SOURCE_DIR +
                                 "/deploy/configs/smoke.pbtxt", dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // The table row: | pushes ok | median ms | ...
  EXPECT_NE(r.out.find("| 5/5 |"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace cemrrl
