#include "cemrrl/sim/rewards.h"

#include <cmath>

namespace cemrrl::sim {

double FormationShaping(Profile profile, double e) {
  if (e < 0.2) return 1.0;
  if (e < 1.0) return -std::tanh(7.5 * e - 3.0);
  if (e < 2.0) return -1.0;
  return profile == Profile::kPaper ? -2.0 : -e;
}

// Discomfort term: paper 0.5·d − 0.1 = 0.5·(d − 0.2); reference 2.5·(d − 0.2).
static double Discomfort(const RewardParams& r, double d_min) {
  return r.discomfort_scale * (d_min - r.discomfort_dist);
}

double LeaderReward(const WorldModel& model, double d_min, bool reached, double dist_before,
                    double dist_after) {
  const RewardParams& r = model.rewards;
  if (d_min < 0.0) return r.collision;
  // Reference: progress shaping 2·(‖p_t − ḡ‖ − ‖p_{t+1} − ḡ‖); paper: progress_scale 0.
  const double progress = r.progress_scale * (dist_before - dist_after);
  const double discomfort = d_min < r.discomfort_dist ? Discomfort(r, d_min) : 0.0;
  if (r.discomfort_additive) return discomfort + (reached ? r.success : progress + r.leader_step);
  if (d_min < r.discomfort_dist) return discomfort + r.leader_step;
  if (reached) return r.success;
  return progress + r.leader_step;
}

double FollowerReward(const WorldModel& model, double d_min, double e, double e_before,
                      double e_after) {
  const RewardParams& r = model.rewards;
  const double f = FormationShaping(model.profile, e);
  if (d_min < 0.0) {
    // Reference: −33.5 + F(e); paper: −0.25.
    return model.profile == Profile::kReference ? r.follower_collision + f
                                                : r.follower_collision;
  }
  const double shaping = r.formation_offset + r.formation_progress * (e_before - e_after);
  const double discomfort = d_min < r.discomfort_dist ? Discomfort(r, d_min) : 0.0;
  if (r.discomfort_additive) return discomfort + f + shaping;
  if (d_min < r.discomfort_dist) return discomfort + shaping;
  return f + shaping;
}

}  // namespace cemrrl::sim
