#include "cemrrl/run/train_metrics.h"

#include "cemrrl/run/util.h"

namespace cemrrl::run {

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
                "ep %lld/%lld | %s ep/s | ETA %s | success(%d) %.0f%% | ext %.2f | r_int %.4f | "
                "q %.3g pi %.3g | rnd %.3g inv %.3g beta %.3g | upd %lld",
                static_cast<long long>(done), static_cast<long long>(total),
                FormatRate(episodes_per_s).c_str(),
                FormatDuration((total - done) / episodes_per_s).c_str(), static_cast<int>(n),
                100.0 * success / n, ext / n, r_int / n, q, pi, b.intrinsic.rnd_loss,
                b.intrinsic.inverse_loss, b.beta, static_cast<long long>(b.ac_updates));
  return buf;
}

}  // namespace cemrrl::run
