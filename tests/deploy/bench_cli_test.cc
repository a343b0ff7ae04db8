// `cemrrl bench distributed --what push` on the smallest setup: every pushed version must be
// seen staged (the actors' statuses) or acting (their transitions); a broken bench, e.g.
// actors that stop producing or no longer announce new weights, reports fewer.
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
  const RunResult r = Cemrrl("bench distributed --what push --actors 2 --pushes 6 --domain " +
                                 std::to_string(domain) + " --config " + CEMRRL_SOURCE_DIR +
                                 "/deploy/configs/smoke.pbtxt", dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // The table rows: | until | pushes ok | median ms | ... Half the pushes are timed to the
  // actors' statuses (staged), half to their transitions (acted).
  EXPECT_NE(r.out.find("| every actor staged it (its status) | 3/3 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| every actor acted with it (a transition back) | 3/3 |"),
            std::string::npos) << r.out;
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl
