#include "cemrrl/run/train_validation.h"

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cemrrl/actor/evaluate.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/run/util.h"

namespace cemrrl::run {
namespace {

constexpr const char* kHeader =
    "episode,humans,episodes,success,collision,timeout,nav_time,afe\n";  // rates in %

// The best success (%) in an existing validation.csv, -1 when it is absent or empty.
Result<double> BestSoFar(const std::string& path) {
  std::ifstream in(path);
  if (!in) return -1.0;
  std::string line;
  double best = -1.0;
  for (int n = 1; std::getline(in, line); ++n) {
    if (n == 1 || line.empty()) continue;  // header
    // episode,humans,episodes,success,...: the 4th field.
    size_t at = 0;
    for (int comma = 0; comma < 3 && at != std::string::npos; ++comma) {
      at = line.find(',', at);
      if (at != std::string::npos) ++at;
    }
    char* end = nullptr;
    const double success = at == std::string::npos ? -1.0 : std::strtod(line.c_str() + at, &end);
    if (at == std::string::npos || end == line.c_str() + at || !(success >= 0.0) ||
        success > 100.0) {
      return InvalidArgument("validation file '" + path + "' line " + std::to_string(n) +
                             ": no success rate in '" + line + "'");
    }
    best = std::max(best, success);
  }
  return best;
}

// best_path <- a hard link to checkpoint, swapped in by rename; a copy where links fail.
Status LinkBest(const std::string& checkpoint, const std::string& best_path) {
  const std::string tmp = best_path + ".tmp";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  std::filesystem::create_hard_link(checkpoint, tmp, ec);
  if (ec) {
    ec.clear();
    std::filesystem::copy_file(checkpoint, tmp, ec);
  }
  if (!ec) std::filesystem::rename(tmp, best_path, ec);
  if (ec) return InvalidArgument("best checkpoint '" + best_path + "': " + ec.message());
  return OkStatus();
}

}  // namespace

Result<CheckpointValidator> CheckpointValidator::Open(const std::string& csv_path,
                                                      std::string best_path, int episodes,
                                                      uint64_t seed) {
  CEMRRL_ASSIGN_OR_RETURN(double best, BestSoFar(csv_path));
  CEMRRL_ASSIGN_OR_RETURN(std::FILE* f, OpenCsvForAppend(csv_path, kHeader, "validation file"));
  std::fclose(f);
  return CheckpointValidator(csv_path, std::move(best_path), episodes, seed, best);
}

Status CheckpointValidator::Validate(InProcessTrainer& t,
                                     const std::string& checkpoint) {
  const learner::TrainOptions& o = t.options();
  CEMRRL_ASSIGN_OR_RETURN(
      std::vector<sim::EpisodeMetrics> episodes,
      actor::EvaluatePolicy(o.world, o.actor, t.ac().Weights(), episodes_, seed_));
  const sim::EvalRow row = sim::Summarize("validation", o.world.num_humans, episodes);
  const int64_t at = t.counters().episodes;
  std::FILE* f = std::fopen(csv_path_.c_str(), "a");
  if (!f) return InvalidArgument("validation file '" + csv_path_ + "': " + std::strerror(errno));
  std::fprintf(f, "%lld,%d,%d,%.2f,%.2f,%.2f,%.6f,%.6f\n", static_cast<long long>(at),
               row.humans, row.episodes, 100 * row.success, 100 * row.collision,
               100 * row.timeout, row.nav_time, row.afe);
  std::fclose(f);
  const double success = 100 * row.success;
  const bool better = success > best_success_;
  if (better) {
    CEMRRL_RETURN_IF_ERROR(LinkBest(checkpoint, best_path_));
    best_success_ = success;
  }
  spdlog::info("validation at episode {}: success {:.1f}% collision {:.1f}% timeout {:.1f}% "
               "over {} episodes{}",
               at, success, 100 * row.collision, 100 * row.timeout, row.episodes,
               better ? " (best so far: " + best_path_ + ")" : "");
  return OkStatus();
}

}  // namespace cemrrl::run
