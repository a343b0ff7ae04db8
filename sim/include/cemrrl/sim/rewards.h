// Extrinsic rewards (docs/behaviour.md §3) as pure functions of the step's measurements, so
// every branch of both profiles is table-testable. Constants come from model.rewards; the
// profile picks the branch structure.
#pragma once

#include "cemrrl/sim/world.h"

namespace cemrrl::sim {

// Formation shaping F(e) (eq. fr): +1 for e < 0.2, −tanh(7.5e − 3) for 0.2 ≤ e < 1,
// −1 for 1 ≤ e < 2, and beyond that −2 (paper) or −e (reference).
double FormationShaping(Profile profile, double e);

// Leader (eq. lr). d_min: the leader's swept separation (m, < 0 = collision); reached:
// ‖p⁰ − ḡ‖ < r⁰ after the move; dist_before/after: ‖p⁰ − ḡ‖ before/after the move
// (used by the reference profile's progress shaping only).
double LeaderReward(const WorldModel& model, double d_min, bool reached, double dist_before,
                    double dist_after);

// Follower (eq. fr). e: formation error ‖p^i − p⁰ − f^i‖ (post-move in the paper profile,
// pre-move in the reference profile; the caller picks). Without a collision it adds
// rewards.formation_offset + rewards.formation_progress·(e_before − e_after).
double FollowerReward(const WorldModel& model, double d_min, double e, double e_before,
                      double e_after);

}  // namespace cemrrl::sim
