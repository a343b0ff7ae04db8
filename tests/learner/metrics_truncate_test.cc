// TruncateMetricsFrom (resume): rows from the restored episode on go, a cut-short last row
// goes, and a failed rewrite leaves the file as it was and no temporary behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cemrrl/learner/metrics_csv.h"

namespace cemrrl::learner {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("cemrrl_truncate_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

constexpr const char* kRows = "episode,success\n1,0\n2,1\n3,1\n4,0";  // row 4 cut short

TEST(TruncateMetrics, DropsRowsFromTheRestoredEpisodeAndACutShortRow) {
  const fs::path dir = FreshDir("drop");
  const fs::path csv = dir / "metrics.csv";
  std::ofstream(csv) << kRows;
  ASSERT_TRUE(TruncateMetricsFrom(csv.string(), 3).ok());
  EXPECT_EQ(Read(csv), "episode,success\n1,0\n2,1\n");
  EXPECT_FALSE(fs::exists(dir / "metrics.csv.tmp"));
  fs::remove_all(dir);
}

TEST(TruncateMetrics, AFullDiskLeavesTheFileAndNoTemporary) {
  ASSERT_TRUE(fs::exists("/dev/full"));
  const fs::path dir = FreshDir("full");
  const fs::path csv = dir / "metrics.csv";
  std::ofstream(csv) << kRows;
  // The rewrite lands on a device that is always full.
  fs::create_symlink("/dev/full", dir / "metrics.csv.tmp");
  const Status s = TruncateMetricsFrom(csv.string(), 3);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("metrics.csv.tmp"), std::string::npos) << s.message();
  EXPECT_EQ(Read(csv), kRows);
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir / "metrics.csv.tmp")));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cemrrl::learner
