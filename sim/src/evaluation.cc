// Episode runner and the statistics of the paper's table (docs/behaviour.md §6).
#include "cemrrl/sim/evaluation.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "cemrrl/base/check.h"

namespace cemrrl::sim {
namespace {

constexpr double kZ95 = 1.959963984540054;  // standard normal 0.975 quantile
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Wilson score interval half-width (hi − lo) / 2 for k successes in n trials:
// z / (1 + z²/n) · sqrt(p(1 − p)/n + z²/(4n²)).
double WilsonHalfWidth(int k, int n) {
  if (n <= 0) return kNaN;
  const double p = static_cast<double>(k) / n, z2 = kZ95 * kZ95;
  return kZ95 / (1.0 + z2 / n) * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
}

struct MeanCi {
  double mean = kNaN;
  double ci = kNaN;
};

// Mean and t half-width t_{n−1} · s / sqrt(n) with the unbiased sample deviation s.
MeanCi MeanWithCi(const std::vector<double>& x) {
  MeanCi r;
  const int n = static_cast<int>(x.size());
  if (n == 0) return r;
  double sum = 0.0;
  for (double v : x) sum += v;
  r.mean = sum / n;
  if (n < 2) return r;
  double ss = 0.0;
  for (double v : x) ss += (v - r.mean) * (v - r.mean);
  r.ci = StudentT95(n - 1) * std::sqrt(ss / (n - 1) / n);
  return r;
}

// Ratio mean R = Σy / Σw (y_k = AFE_k·steps_k, w_k = steps_k) with the linearised
// variance Σ(y_k − R w_k)² / (n (n − 1) w̄²) and a t half-width.
MeanCi RatioWithCi(const std::vector<double>& y, const std::vector<double>& w) {
  MeanCi r;
  const int n = static_cast<int>(y.size());
  double sy = 0.0, sw = 0.0;
  for (int k = 0; k < n; ++k) {
    sy += y[k];
    sw += w[k];
  }
  if (n == 0 || sw <= 0.0) return r;
  r.mean = sy / sw;
  if (n < 2) return r;
  const double w_bar = sw / n;
  double ss = 0.0;
  for (int k = 0; k < n; ++k) ss += (y[k] - r.mean * w[k]) * (y[k] - r.mean * w[k]);
  r.ci = StudentT95(n - 1) * std::sqrt(ss / (n * (n - 1.0))) / w_bar;
  return r;
}

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

// "94.1 ± 1.5"; "–" for an undefined mean, no ± for an undefined CI.
std::string PlusMinus(double v, double ci, double scale, const char* f) {
  if (std::isnan(v)) return "–";
  std::string s = Fmt(f, v * scale);
  if (!std::isnan(ci)) s += " ± " + Fmt(f, ci * scale);
  return s;
}

// Navigation time and AFE are means over the successful episodes: over fewer than 10 a
// confidence interval says nothing (two successes gave 16.88 ± 49.24), so the cell gives n.
constexpr int kMinSuccessesForCi = 10;
std::string OverSuccesses(const EvalRow& r, double v, double ci, const char* f) {
  if (r.seeds >= 2 || r.successes >= kMinSuccessesForCi || std::isnan(v)) {
    return PlusMinus(v, ci, 1, f);
  }
  return Fmt(f, v) + " (n " + std::to_string(r.successes) + ")";
}

std::string CsvQuote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

double StudentT95(int dof) {
  CEMRRL_CHECK_MSG(dof >= 1, "dof %d", dof);
  static constexpr double kTable[30] = {
      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof <= 30) return kTable[dof - 1];
  // Cornish–Fisher expansion of the t quantile in 1/ν (error < 1e-5 for ν > 30).
  const double z = kZ95, n = dof;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z, z9 = z7 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n) +
         (79 * z9 + 776 * z7 + 1482 * z5 - 1920 * z3 - 945 * z) / (92160 * n * n * n * n);
}

EvalRow Summarize(const std::string& method, int humans,
                  const std::vector<EpisodeMetrics>& episodes) {
  EvalRow row;
  row.method = method;
  row.humans = humans;
  row.episodes = static_cast<int>(episodes.size());
  int collisions = 0, timeouts = 0;
  std::vector<double> nav, afe_weighted, steps;
  for (const EpisodeMetrics& e : episodes) {
    CEMRRL_CHECK_MSG(e.outcome != Outcome::kRunning, "episode still running");
    if (e.outcome == Outcome::kCollision) ++collisions;
    if (e.outcome == Outcome::kTimeout) ++timeouts;
    if (e.outcome != Outcome::kSuccess) continue;
    ++row.successes;
    nav.push_back(e.nav_time);
    afe_weighted.push_back(e.afe * e.steps);
    steps.push_back(e.steps);
  }
  const int n = row.episodes;
  const double inv_n = n > 0 ? 1.0 / n : kNaN;
  row.success = row.successes * inv_n;
  row.collision = collisions * inv_n;
  row.timeout = timeouts * inv_n;
  row.success_ci = WilsonHalfWidth(row.successes, n);
  row.collision_ci = WilsonHalfWidth(collisions, n);
  row.timeout_ci = WilsonHalfWidth(timeouts, n);
  const MeanCi nav_ci = MeanWithCi(nav);
  row.nav_time = nav_ci.mean;
  row.nav_time_ci = nav_ci.ci;
  const MeanCi afe_ci = RatioWithCi(afe_weighted, steps);
  row.afe = afe_ci.mean;
  row.afe_ci = afe_ci.ci;
  return row;
}

EvalRow AcrossSeeds(const std::string& method, const std::vector<EvalRow>& per_seed) {
  CEMRRL_CHECK_MSG(per_seed.size() >= 2, "AcrossSeeds of %zu rows", per_seed.size());
  EvalRow row;
  row.method = method;
  row.humans = per_seed.front().humans;
  row.episodes = per_seed.front().episodes;
  row.seeds = static_cast<int>(per_seed.size());
  const auto across = [&](double EvalRow::*value, double* mean, double* ci) {
    std::vector<double> x;
    for (const EvalRow& r : per_seed) {
      CEMRRL_CHECK_MSG(r.humans == row.humans, "AcrossSeeds mixes %d and %d pedestrians",
                       r.humans, row.humans);
      if (!std::isnan(r.*value)) x.push_back(r.*value);
    }
    const MeanCi m = MeanWithCi(x);
    *mean = m.mean;
    *ci = m.ci;
  };
  across(&EvalRow::success, &row.success, &row.success_ci);
  across(&EvalRow::collision, &row.collision, &row.collision_ci);
  across(&EvalRow::timeout, &row.timeout, &row.timeout_ci);
  across(&EvalRow::nav_time, &row.nav_time, &row.nav_time_ci);
  across(&EvalRow::afe, &row.afe, &row.afe_ci);
  for (const EvalRow& r : per_seed) row.successes += r.successes;
  return row;
}

std::string MarkdownTable(const std::vector<EvalRow>& rows) {
  std::string s =
      "| method | peds | episodes | success % | collision % | timeout % | navigation time s "
      "| AFE m |\n|---|---|---|---|---|---|---|---|\n";
  for (const EvalRow& r : rows) {
    const std::string method =
        r.seeds >= 2 ? r.method + ", " + std::to_string(r.seeds) + " seeds" : r.method;
    s += "| " + method + " | " + std::to_string(r.humans) + " | " +
         std::to_string(r.episodes) + " | " + PlusMinus(r.success, r.success_ci, 100, "%.1f") +
         " | " + PlusMinus(r.collision, r.collision_ci, 100, "%.1f") + " | " +
         PlusMinus(r.timeout, r.timeout_ci, 100, "%.1f") + " | " +
         OverSuccesses(r, r.nav_time, r.nav_time_ci, "%.2f") + " | " +
         OverSuccesses(r, r.afe, r.afe_ci, "%.3f") + " |\n";
  }
  return s;
}

std::string CsvTable(const std::vector<EvalRow>& rows) {
  std::string s =
      "method,humans,episodes,success_pct,success_pct_ci95,collision_pct,collision_pct_ci95,"
      "timeout_pct,timeout_pct_ci95,nav_time_s,nav_time_s_ci95,afe_m,afe_m_ci95,seeds\n";
  for (const EvalRow& r : rows) {
    s += CsvQuote(r.method) + "," + std::to_string(r.humans) + "," + std::to_string(r.episodes);
    const double values[10] = {100 * r.success,   100 * r.success_ci, 100 * r.collision,
                               100 * r.collision_ci, 100 * r.timeout, 100 * r.timeout_ci,
                               r.nav_time,         r.nav_time_ci,      r.afe,
                               r.afe_ci};
    for (double v : values) {
      s += ',';
      s += std::isnan(v) ? std::string("nan") : Fmt("%.6g", v);
    }
    s += "," + std::to_string(r.seeds);
    s += "\n";
  }
  return s;
}

std::vector<EpisodeMetrics> RunEpisodes(const WorldModel& model, int episodes, uint64_t seed,
                                        const std::function<JointAction(const Env&)>& policy,
                                        const std::function<void(int, int)>& progress) {
  CEMRRL_CHECK_MSG(episodes >= 0, "episodes %d", episodes);
  std::vector<EpisodeMetrics> out;
  out.reserve(episodes);
  Env env(model, seed);
  for (int k = 0; k < episodes; ++k) {
    // Episode k depends on seed + k only (see the header's seed scheme).
    env.rng().Seed(seed + static_cast<uint64_t>(k));
    env.Reset();
    while (!env.done()) env.Step(policy(env));
    out.push_back(env.metrics());
    if (progress) progress(k + 1, episodes);
  }
  return out;
}

}  // namespace cemrrl::sim
