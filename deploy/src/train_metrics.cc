#include "train_metrics.h"

#include <filesystem>

#include "cli_util.h"

namespace cemrrl::deploy {
namespace {

constexpr const char* kHeader =
    "episode,steps,outcome,nav_time,afe,ext_return_0,ext_return_1,ext_return_2,ext_return_sum,"
    "mean_r_int,policy_version,ac_updates,intrinsic_updates,ac_updates_episode,ac_lr,"
    "critic_loss_0,critic_loss_1,critic_loss_2,actor_loss_0,actor_loss_1,actor_loss_2,"
    "alpha_loss_0,alpha_loss_1,alpha_loss_2,alpha_0,alpha_1,alpha_2,mean_log_prob_0,"
    "mean_log_prob_1,mean_log_prob_2,mean_q_0,mean_q_1,mean_q_2,rnd_loss,inverse_loss,"
    "beta_loss,beta,fast_lr,env_seconds,score_seconds,intrinsic_update_seconds,ac_seconds,"
    "hit_pedestrian,hit_robot,novelty,bonus,entropy_term,clone_weight,clone_loss\n";  // bit i = robot i collided with a pedestrian / a robot

}  // namespace

Result<std::unique_ptr<MetricsCsv>> MetricsCsv::Open(const std::string& path) {
  CEMRRL_ASSIGN_OR_RETURN(std::FILE* f, OpenCsvForAppend(path, kHeader, "metrics file"));
  return std::make_unique<MetricsCsv>(f);
}

MetricsCsv::~MetricsCsv() { std::fclose(f_); }

void MetricsCsv::Append(const learner::EpisodeReport& r) {
  std::fprintf(f_, "%lld,%d,%s,%.4f,%.6g", static_cast<long long>(r.episode), r.steps,
               sim::OutcomeName(r.outcome), r.nav_time, r.afe);
  for (double v : r.ext_return) std::fprintf(f_, ",%.6g", v);
  std::fprintf(f_, ",%.6g,%.6g,%lld,%lld,%lld,%d,%.6g", r.ext_return_sum, r.mean_r_int,
               static_cast<long long>(r.policy_version), static_cast<long long>(r.ac_updates),
               static_cast<long long>(r.intrinsic_updates), r.ac.updates, r.ac.lr);
  for (const auto& s : r.ac.last) std::fprintf(f_, ",%.6g", s.critic_loss);
  for (const auto& s : r.ac.last) std::fprintf(f_, ",%.6g", s.actor_loss);
  for (const auto& s : r.ac.last) std::fprintf(f_, ",%.6g", s.alpha_loss);
  for (double a : r.alpha) std::fprintf(f_, ",%.6g", a);
  for (const auto& s : r.ac.last) std::fprintf(f_, ",%.6g", s.mean_log_prob);
  for (const auto& s : r.ac.last) std::fprintf(f_, ",%.6g", s.mean_q);
  std::fprintf(f_, ",%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d", r.intrinsic.rnd_loss,
               r.intrinsic.inverse_loss, r.intrinsic.beta_loss, r.beta, r.fast_lr, r.env_seconds,
               r.score_seconds, r.intrinsic_update_seconds, r.ac_seconds, r.hit_pedestrian,
               r.hit_robot);
  double clone_loss = 0;
  for (const auto& s : r.ac.last) clone_loss += s.clone_loss / 3;
  std::fprintf(f_, ",%.6g,%.6g,%.6g,%.6g,%.6g\n", r.mean_novelty, r.mean_bonus, r.mean_entropy,
               r.ac.clone_weight, clone_loss);
  std::fflush(f_);
}

void TrainWindow::Add(const learner::EpisodeReport& r) {
  last_.push_back(r);
  if (static_cast<int>(last_.size()) > window_) last_.pop_front();
}

std::string TrainWindow::Line(int64_t total, double episodes_per_s) const {
  if (last_.empty()) return "train: starting";
  double success = 0, ext = 0, r_int = 0, q = 0, pi = 0;
  for (const learner::EpisodeReport& r : last_) {
    success += r.outcome == sim::Outcome::kSuccess;
    ext += r.ext_return_sum;
    r_int += r.mean_r_int;
  }
  const learner::EpisodeReport& b = last_.back();
  for (const auto& s : b.ac.last) {
    q += s.critic_loss / 3;
    pi += s.actor_loss / 3;
  }
  const double n = static_cast<double>(last_.size());
  const int64_t done = b.episode + 1;
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "ep %lld/%lld | %s ep/s | ETA %s | succ(%d) %.0f%% | ext %.2f | r_int %.4f | "
                "q %.3g pi %.3g | rnd %.3g inv %.3g beta %.3g | upd %lld",
                static_cast<long long>(done), static_cast<long long>(total),
                FormatRate(episodes_per_s).c_str(),
                FormatDuration((total - done) / episodes_per_s).c_str(), static_cast<int>(n),
                100.0 * success / n, ext / n, r_int / n, q, pi, b.intrinsic.rnd_loss,
                b.intrinsic.inverse_loss, b.beta, static_cast<long long>(b.ac_updates));
  return buf;
}

}  // namespace cemrrl::deploy
