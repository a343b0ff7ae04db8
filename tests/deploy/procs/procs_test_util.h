// Helpers of the multi-process tests: a unique run id and DDS domain per test, the smoke
// config with the test's overrides (the same strings go to the child processes), logs.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"

namespace cemrrl::testing {

inline std::string SourcePath(const std::string& rel) {
  return std::string(CEMRRL_SOURCE_DIR) + "/" + rel;
}
inline std::string SmokeConfig() { return SourcePath("deploy/configs/smoke.pbtxt"); }
inline std::string LoopbackXml() { return SourcePath("deploy/cyclonedds/loopback.xml"); }

// Domain 100..229 from the pid (runs of one test suite in parallel rarely collide, and the
// run id partition keeps them apart if they do).
inline int UniqueDomain(int salt) { return 100 + (static_cast<int>(::getpid()) * 7 + salt) % 130; }
inline std::string UniqueRunId(const std::string& test) {
  return "procs-" + test + "-" + std::to_string(::getpid());
}

// Removes the binary's log directories after its last test when every test passed: a
// failing run keeps them for its logs, a passing one leaves nothing behind (each suite run
// used to leave ~50 MB of checkpoints and logs in /tmp).
class LogDirs : public ::testing::Environment {
 public:
  static LogDirs& Get() {
    static LogDirs* const dirs = [] {
      auto* d = new LogDirs;
      ::testing::AddGlobalTestEnvironment(d);  // gtest owns and deletes it
      return d;
    }();
    return *dirs;
  }
  void Add(const std::filesystem::path& dir) { dirs_.push_back(dir); }
  void TearDown() override {
    if (!::testing::UnitTest::GetInstance()->Passed()) return;
    std::error_code ec;
    for (const std::filesystem::path& dir : dirs_) std::filesystem::remove_all(dir, ec);
  }

 private:
  std::vector<std::filesystem::path> dirs_;
};

// A fresh log directory for the children of one test.
inline std::filesystem::path LogDir(const std::string& test) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("cemrrl_procs_" + test + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  LogDirs::Get().Add(dir);
  return dir;
}

// argv of `cemrrl <command> --config smoke --set s...` plus extra.
inline std::vector<std::string> CemrrlArgs(const std::string& command,
                                           const std::vector<std::string>& sets,
                                           const std::vector<std::string>& extra) {
  std::vector<std::string> argv = {CEMRRL_BIN, command, "--config", SmokeConfig()};
  for (const std::string& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

}  // namespace cemrrl::testing
