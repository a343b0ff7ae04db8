// Evaluation of a joint policy over test episodes and the paper's table (docs/behaviour.md §6).
//
// Seed scheme: episode k of a run seeded `seed` is played by an Env whose Rng is reseeded
// with seed + k before Reset(), so every episode depends on its own seed only. Test seeds
// start at EvalSeed(humans) = 1'000'000'000 + humans·1'000'000; training seeds (actor
// base_seed + env id) must stay below 1'000'000'000, so test and training episodes never
// share a seed and, with ≤ 1'000'000 episodes per scenario, all test seeds are distinct.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cemrrl/sim/env.h"

namespace cemrrl::sim {

inline constexpr uint64_t kEvalSeedBase = 1'000'000'000;
inline constexpr uint64_t kEvalSeedsPerScenario = 1'000'000;

// First test seed of the scenario with `humans` pedestrians.
constexpr uint64_t EvalSeed(int humans) {
  return kEvalSeedBase + static_cast<uint64_t>(humans) * kEvalSeedsPerScenario;
}

// One row of the table. Rates are fractions in [0, 1]; *_ci are 95% half-widths: Wilson
// score interval half-width for rates, Student t for means. Means over zero successful
// episodes are NaN (and their CI too; a CI over one episode is NaN).
struct EvalRow {
  std::string method;
  int humans = 0;
  int episodes = 0;
  int successes = 0;
  double success = 0.0, success_ci = 0.0;
  double collision = 0.0, collision_ci = 0.0;
  double timeout = 0.0, timeout_ci = 0.0;
  double nav_time = 0.0, nav_time_ci = 0.0;  // s, mean over successful episodes
  // m: mean over all steps of the successful episodes (episodes weighted by their step
  // counts) of the followers' mean formation error; CI by the ratio-estimator variance.
  double afe = 0.0, afe_ci = 0.0;
  // 0: one policy, CIs over its episodes. n >= 2: the mean over n independently trained
  // policies (seeds), every CI a Student-t half-width across them (AcrossSeeds).
  int seeds = 0;
};

// Builds the row. Every episode must have finished (outcome != kRunning).
EvalRow Summarize(const std::string& method, int humans,
                  const std::vector<EpisodeMetrics>& episodes);

// The row of several seeds of one method on one scenario: every figure is the mean of the
// per-seed figures (nav time and AFE over the seeds that had a success), its CI the t
// half-width across seeds (n - 1 degrees of freedom), episodes the per-seed count.
// CHECKs >= 2 rows of the same pedestrian count.
EvalRow AcrossSeeds(const std::string& method, const std::vector<EvalRow>& per_seed);

// Paper-style Markdown table: method | peds | episodes | success % | collision % |
// timeout % | navigation time s | AFE m, each "value ± CI"; NaN prints as "–". A row over
// seeds says so after its method ("MR-SAC, 3 seeds").
std::string MarkdownTable(const std::vector<EvalRow>& rows);

// CSV with a header line; rates in percent, one *_ci95 column after each value; a last
// column `seeds` (0 for a single policy).
std::string CsvTable(const std::vector<EvalRow>& rows);

// Plays `episodes` episodes of `model` (episode k seeded seed + k, see above) with
// `policy`, which is called once per step on the live env. progress(done, total), if set,
// is called after every episode.
std::vector<EpisodeMetrics> RunEpisodes(
    const WorldModel& model, int episodes, uint64_t seed,
    const std::function<JointAction(const Env&)>& policy,
    const std::function<void(int done, int total)>& progress = {});

// Two-sided 95% critical value of Student's t with `dof` ≥ 1 degrees of freedom (exact
// table to 30, Cornish–Fisher expansion beyond; 1.959964 as dof → ∞).
double StudentT95(int dof);

}  // namespace cemrrl::sim
