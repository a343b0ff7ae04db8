// Suites of `cemrrl bench <suite>`. Each suite lives in its own bench_<suite>.cc and
// registers itself like a command (it becomes a sub-subcommand of `bench`, so it adds its
// own options):
//   static const BenchSuiteRegistrar kSuite{"nn", "Network update costs", &SetUp};
// Convention: print a small Markdown table on stdout (with the command line and machine
// above it, see MachineDescription) and return 0 / 1 / 2 like any command.
#pragma once

#include <string>
#include <vector>

#include "command.h"

namespace cemrrl::deploy {

std::vector<CommandInfo>& BenchSuites();

struct BenchSuiteRegistrar {
  BenchSuiteRegistrar(std::string name, std::string description, CommandSetUp set_up) {
    BenchSuites().push_back(
        {std::move(name), std::move(description), std::move(set_up), /*example=*/""});
  }
};

// "2 × Intel(R) Xeon(R) ... (nproc 2)": CPU model from /proc/cpuinfo and the online cores.
std::string MachineDescription();

}  // namespace cemrrl::deploy
