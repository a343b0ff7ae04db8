#include "cemrrl/learner/metrics_csv.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace cemrrl::learner {
namespace {

// hit_pedestrian / hit_robot: bit i = robot i collided with a pedestrian / a robot.
constexpr const char* kHeader =
    "episode,steps,outcome,nav_time,afe,ext_return_0,ext_return_1,ext_return_2,ext_return_sum,"
    "mean_r_int,policy_version,ac_updates,intrinsic_updates,ac_updates_episode,ac_lr,"
    "critic_loss_0,critic_loss_1,critic_loss_2,actor_loss_0,actor_loss_1,actor_loss_2,"
    "alpha_loss_0,alpha_loss_1,alpha_loss_2,alpha_0,alpha_1,alpha_2,mean_log_prob_0,"
    "mean_log_prob_1,mean_log_prob_2,mean_q_0,mean_q_1,mean_q_2,rnd_loss,inverse_loss,"
    "beta_loss,beta,fast_lr,env_seconds,score_seconds,intrinsic_update_seconds,ac_seconds,"
    "hit_pedestrian,hit_robot,novelty,bonus,entropy_term,clone_weight,clone_loss,"
    "anchored,wall_seconds,actor,env,actor_episode,version_lag\n";

void Add(std::string* out, const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  *out += buf;
}

// Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "," + std::to_string(...).
void AddInt(std::string* out, int64_t v) {
  *out += ',';
  *out += std::to_string(v);
}

}  // namespace

const std::string& MetricsHeader() {
  static const std::string h = kHeader;
  return h;
}

const std::vector<std::string>& MetricsColumns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c;
    std::stringstream ss(std::string(kHeader, std::strlen(kHeader) - 1));
    for (std::string name; std::getline(ss, name, ',');) c.push_back(name);
    return c;
  }();
  return cols;
}

int MetricsColumn(const std::string& name) {
  const std::vector<std::string>& c = MetricsColumns();
  for (size_t i = 0; i < c.size(); ++i) {
    if (c[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string MetricsRow(const EpisodeReport& r, const EpisodeOrigin& o) {
  std::string s = std::to_string(r.episode);
  AddInt(&s, r.steps);
  s += ',';
  s += sim::OutcomeName(r.outcome);
  Add(&s, ",%.4f", r.nav_time);
  Add(&s, ",%.6g", r.afe);
  for (double v : r.ext_return) Add(&s, ",%.6g", v);
  Add(&s, ",%.6g", r.ext_return_sum);
  Add(&s, ",%.6g", r.mean_r_int);
  for (int64_t v : {r.policy_version, r.ac_updates, r.intrinsic_updates,
                    static_cast<int64_t>(r.ac.updates)}) {
    AddInt(&s, v);
  }
  Add(&s, ",%.6g", r.ac.lr);
  for (const auto& x : r.ac.last) Add(&s, ",%.6g", x.critic_loss);
  for (const auto& x : r.ac.last) Add(&s, ",%.6g", x.actor_loss);
  for (const auto& x : r.ac.last) Add(&s, ",%.6g", x.alpha_loss);
  for (double a : r.alpha) Add(&s, ",%.6g", a);
  for (const auto& x : r.ac.last) Add(&s, ",%.6g", x.mean_log_prob);
  for (const auto& x : r.ac.last) Add(&s, ",%.6g", x.mean_q);
  for (double v : {r.intrinsic.rnd_loss, r.intrinsic.inverse_loss, r.intrinsic.beta_loss, r.beta,
                   r.fast_lr, r.env_seconds, r.score_seconds, r.intrinsic_update_seconds,
                   r.ac_seconds}) {
    Add(&s, ",%.6g", v);
  }
  AddInt(&s, r.hit_pedestrian);
  AddInt(&s, r.hit_robot);
  double clone_loss = 0;
  for (const auto& x : r.ac.last) clone_loss += x.clone_loss / kRobots;
  double anchored = 0;  // share of the batch the residual anchor applied to (Q-filter)
  for (const auto& x : r.ac.last) anchored += x.anchored / kRobots;
  for (double v : {r.mean_novelty, r.mean_bonus, r.mean_entropy, r.ac.clone_weight, clone_loss,
                   anchored}) {
    Add(&s, ",%.6g", v);
  }
  Add(&s, ",%.3f", o.wall_seconds);
  for (int64_t v : {static_cast<int64_t>(o.actor), static_cast<int64_t>(o.env),
                    static_cast<int64_t>(o.actor_episode), o.version_lag}) {
    AddInt(&s, v);
  }
  s += '\n';
  return s;
}

Result<std::unique_ptr<MetricsCsv>> MetricsCsv::Open(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  std::string first;
  {
    std::ifstream in(path);
    std::getline(in, first);
  }
  if (!first.empty() && first + "\n" != MetricsHeader()) {
    return FailedPrecondition("metrics file '" + path + "' has another header (an older "
                              "schema?); give the run a new folder");
  }
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (!f) return InvalidArgument("metrics file '" + path + "': " + std::strerror(errno));
  if ((first.empty() && std::fputs(kHeader, f) < 0) || std::fflush(f) != 0) {
    const std::string why = std::strerror(errno);
    std::fclose(f);
    return Internal("metrics file '" + path + "': cannot write: " + why);
  }
  return std::make_unique<MetricsCsv>(f, path);
}

MetricsCsv::~MetricsCsv() { std::fclose(f_); }

void MetricsCsv::Append(const EpisodeReport& r, const EpisodeOrigin& o) {
  AppendLine(MetricsRow(r, o));
}

void MetricsCsv::AppendLine(const std::string& row) {
  if (!status_.ok()) return;
  if (std::fputs(row.c_str(), f_) < 0 || std::fflush(f_) != 0) {
    status_ = DataLoss("metrics file '" + path_ + "': write failed: " + std::strerror(errno) +
                       " (rows from here on are lost)");
  }
}

Status TruncateMetricsFrom(const std::string& path, int64_t episode) {
  std::ifstream in(path);
  if (!in) return OkStatus();
  std::string kept, line;
  bool header = true, dropped = false;
  while (std::getline(in, line)) {
    // A last line without its newline is a row cut short by a crash: never kept.
    const bool complete = !in.eof();
    if (header || (complete && std::atoll(line.c_str()) < episode)) {
      kept += line + "\n";
    } else {
      dropped = true;
    }
    header = false;
  }
  in.close();
  if (!dropped) return OkStatus();
  const std::string tmp = path + ".tmp";
  std::error_code ec;
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out.is_open()) return Internal("cannot write '" + tmp + "'");  // nothing of ours there
    out << kept;
    out.close();
    // A partial copy left behind would hold space that a full disk is already short of.
    if (!out) {
      std::filesystem::remove(tmp, ec);
      return Internal("cannot write '" + tmp + "'");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    return Internal("cannot replace '" + path + "': " + why);
  }
  return OkStatus();
}

}  // namespace cemrrl::learner
