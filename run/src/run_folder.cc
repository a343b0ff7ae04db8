#include "cemrrl/run/run_folder.h"

#include <dds/version.h>
#include <google/protobuf/stubs/common.h>
#include <spdlog/version.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#include "cemrrl/base/logging.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/scenario.h"
#include "cemrrl/run/util.h"
#include "cemrrl/run/eval_table.h"
#include "cemrrl/run/launcher_eval.h"
#include "cemrrl/run/run_config.h"
#include "cemrrl/run/version.h"

namespace cemrrl::run {
namespace fs = std::filesystem;
namespace {

std::string& CommandLineStore() {
  static std::string line;
  return line;
}

// Quoted only where a shell would split it, so the line can be pasted again.
std::string ShellWord(const std::string& w) {
  if (!w.empty() && w.find_first_of(" \t\"'\\$`()<>|;&*?[]{}!#~") == std::string::npos) return w;
  std::string q = "'";
  for (char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const size_t colon = line.find(':');
    if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
  }
  return "unknown";
}

std::string HostName() {
  char buf[256] = {};
  return ::gethostname(buf, sizeof(buf) - 1) == 0 ? buf : "unknown";
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string Compiler() {
#if defined(__clang__)
  return std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("gcc ") + __VERSION__;
#else
  return "unknown";
#endif
}

std::string Versions() {
  const int pb = GOOGLE_PROTOBUF_VERSION;
  return "eigen=" + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
         "." + std::to_string(EIGEN_MINOR_VERSION) + "\nprotobuf=" + std::to_string(pb / 1000000) +
         "." + std::to_string(pb / 1000 % 1000) + "." + std::to_string(pb % 1000) +
         "\ncyclonedds=" + DDS_VERSION + "\nspdlog=" + std::to_string(SPDLOG_VER_MAJOR) + "." +
         std::to_string(SPDLOG_VER_MINOR) + "." + std::to_string(SPDLOG_VER_PATCH) +
         "\ncompiler=" + Compiler() + "\n";
}

// The scenario's parameters as comment lines: the text stays a loadable config, and
// k_nearest shows the value the run uses (networks.nearest_pedestrians replaces the
// scenario's).
Result<std::string> ResolvedScenario(const proto::RunConfig& config) {
  CEMRRL_ASSIGN_OR_RETURN(learner::TrainOptions train, learner::MakeTrainOptions(config));
  std::string out = "\n# scenario \"" + config.scenario() +
                    "\" resolved (`cemrrl scenarios` explains each parameter):\n";
  for (const sim::ScenarioParam& p : sim::ScenarioParameters()) {
    Result<std::string> v = sim::ScenarioParamValue(train.world, p.name);
    out += "#   " + p.name + "=" + (v.ok() ? *v : "-") + "\n";
  }
  return out;
}

}  // namespace

void SetCommandLine(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    if (i) line += ' ';
    line += ShellWord(argv[i]);
  }
  CommandLineStore() = line;
}

const std::string& CommandLine() { return CommandLineStore(); }

Status CheckNewRunFolder(const std::string& dir, const std::string& flag) {
  std::error_code ec;
  for (const char* f : {"config.pbtxt", "metrics.csv", "checkpoints"}) {
    if (fs::exists(fs::path(dir) / f, ec)) {
      return InvalidArgument("run folder '" + dir + "' already holds a run: continue it with "
                             "--resume " + dir + ", or give another " + flag);
    }
  }
  return OkStatus();
}

std::string RunFolderOf(const std::string& resume) {
  std::error_code ec;
  fs::path p = fs::absolute(resume, ec).lexically_normal();
  if (p.has_filename() && fs::is_regular_file(p, ec)) p = p.parent_path();
  if (p.filename().empty()) p = p.parent_path();  // a trailing slash
  if (p.filename() == "checkpoints") p = p.parent_path();
  return fs::exists(p / "config.pbtxt", ec) ? p.string() : "";
}

Result<std::string> ResolvedConfigText(const proto::RunConfig& config) {
  CEMRRL_ASSIGN_OR_RETURN(std::string scenario, ResolvedScenario(config));
  return "# effective configuration, every field (--algo " + AlgoFlagOf(config) + ")\n" +
         idl::ConfigToTextWithDefaults(config) + scenario;
}

Status WriteResolvedConfig(const std::string& dir, const proto::RunConfig& config) {
  CEMRRL_ASSIGN_OR_RETURN(std::string text, ResolvedConfigText(config));
  return WriteTextFile(dir + "/config.pbtxt", text);
}

Status WriteRunInfo(const std::string& dir, const std::string& mode, bool resumed) {
  const std::string path = dir + "/run.txt";
  std::string old;
  int session = 0;
  if (resumed) {
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) {
      old += line + "\n";
      if (line.rfind("resume", 0) == 0 && line.find(".start_time=") != std::string::npos) {
        ++session;
      }
    }
  }
  const std::string prefix = old.empty() ? "" : "resume" + std::to_string(session + 1) + ".";
  std::string text = "command=" + CommandLine() + "\nmode=" + mode + "\nversion=" + kVersion +
                     "\ngit_describe=" + kGitDescribe + "\nhost=" + HostName() +
                     "\ncpu_model=" + CpuModel() +
                     "\ncpu_cores=" + std::to_string(std::thread::hardware_concurrency()) + "\n" +
                     Versions() + "start_time=" + UtcNow() + "\n";
  if (!prefix.empty()) {
    std::string prefixed;
    size_t at = 0;
    for (size_t nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1) {
      prefixed += prefix + text.substr(at, nl + 1 - at);
    }
    text = prefixed;
  }
  return WriteTextFile(path, old + text);
}

int EvaluateIntoRunFolder(const proto::RunConfig& config, const std::string& checkpoint_dir,
                          const std::optional<idl::PolicyWeightsMsg>& weights, int episodes,
                          const std::string& run_dir, const std::string& command) {
  if (episodes <= 0) return 0;
  std::string source;
  Result<std::vector<sim::EvalRow>> rows =
      EvaluateFinalPolicy(config, checkpoint_dir, weights, episodes, &source);
  if (!rows.ok()) {
    spdlog::warn("evaluation skipped: {}", rows.status().message());
    return 0;
  }
  const std::string table = sim::MarkdownTable(*rows) + "\n" + EvalLegend(false);
  std::fprintf(stdout, "\nEvaluation (%s, %d episodes per pedestrian count):\n\n%s",
               source.c_str(), episodes, table.c_str());
  std::fflush(stdout);
  Status st = WriteTextFile(run_dir + "/eval.md", "<!-- " + source + " -->\n\n" + table);
  if (st.ok()) st = WriteTextFile(run_dir + "/eval.csv", sim::CsvTable(*rows));
  return st.ok() ? 0 : ReportError(command, st);
}

}  // namespace cemrrl::run
