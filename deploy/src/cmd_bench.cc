// `cemrrl bench <suite>`: micro-benchmarks of the running system; every suite is a
// sub-subcommand registered through bench_suites.h.
#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include "bench_suites.h"

namespace cemrrl::deploy {

std::vector<CommandInfo>& BenchSuites() {
  static std::vector<CommandInfo> suites;
  return suites;
}

std::string MachineDescription() {
  std::ifstream f("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) model = line.substr(colon + 2);
      break;
    }
  }
  return model + " (nproc " + std::to_string(std::thread::hardware_concurrency()) + ")";
}

namespace {

std::function<int()> SetUp(CLI::App* sub) {
  sub->require_subcommand(1);
  auto runners = std::make_shared<std::map<CLI::App*, std::function<int()>>>();
  std::vector<CommandInfo>& suites = BenchSuites();
  std::sort(suites.begin(), suites.end(),
            [](const CommandInfo& a, const CommandInfo& b) { return a.name < b.name; });
  for (const CommandInfo& s : suites) {
    CLI::App* suite = sub->add_subcommand(s.name, s.description);
    (*runners)[suite] = s.set_up(suite);
  }
  return [runners] {
    for (auto& [suite, run] : *runners) {
      if (suite->parsed()) return run();
    }
    return 2;
  };
}

const CommandRegistrar kReg{"bench", "Benchmark suites: bench <suite> (sim, ...)", &SetUp,
                            "cemrrl bench sim"};

}  // namespace
}  // namespace cemrrl::deploy
