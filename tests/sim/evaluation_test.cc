#include "cemrrl/sim/evaluation.h"

#include <gtest/gtest.h>

#include <limits>

#include <cmath>
#include <sstream>

#include "cemrrl/sim/scenario.h"

namespace cemrrl::sim {
namespace {

EpisodeMetrics MakeEpisode(Outcome o, int steps, double afe) {
  EpisodeMetrics m;
  m.outcome = o;
  m.steps = steps;
  m.nav_time = 0.25 * steps;
  m.afe = afe;
  return m;
}

// 2 successes (40 steps, AFE 0.5; 20 steps, AFE 1.0), a collision and a timeout whose
// (large) AFE and times must not enter the means.
std::vector<EpisodeMetrics> MakeFour() {
  return {MakeEpisode(Outcome::kSuccess, 40, 0.5), MakeEpisode(Outcome::kSuccess, 20, 1.0),
          MakeEpisode(Outcome::kCollision, 10, 2.0), MakeEpisode(Outcome::kTimeout, 84, 0.1)};
}

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(Evaluation, SummarizeRatesMeansAndHandComputedCis) {
  const EvalRow r = Summarize("X", 5, MakeFour());
  EXPECT_EQ(r.method, "X");
  EXPECT_EQ(r.humans, 5);
  EXPECT_EQ(r.episodes, 4);
  EXPECT_EQ(r.successes, 2);
  EXPECT_DOUBLE_EQ(r.success, 0.5);
  EXPECT_DOUBLE_EQ(r.collision, 0.25);
  EXPECT_DOUBLE_EQ(r.timeout, 0.25);
  // Wilson: z/(1 + z²/n)·sqrt(p(1 − p)/n + z²/4n²) with z = 1.95996, n = 4.
  EXPECT_NEAR(r.success_ci, 0.349961, 1e-5);
  EXPECT_NEAR(r.collision_ci, 0.326885, 1e-5);
  EXPECT_NEAR(r.timeout_ci, 0.326885, 1e-5);
  // Navigation time over the successes only: mean(10, 5) = 7.5, s = 3.5355, t₁ = 12.706.
  EXPECT_DOUBLE_EQ(r.nav_time, 7.5);
  EXPECT_NEAR(r.nav_time_ci, 12.706 * 2.5, 1e-9);
  // AFE over the steps of the successes: (0.5·40 + 1.0·20) / 60 (not the episode mean 0.75).
  EXPECT_NEAR(r.afe, 2.0 / 3.0, 1e-12);
  // Ratio-estimator CI: t₁·sqrt(Σ(y − R w)²/(n(n − 1)))/w̄ = 12.706·6.6667/30.
  EXPECT_NEAR(r.afe_ci, 2.8235556, 1e-6);
}

TEST(Evaluation, WilsonForLargerSamplesAndEdgeRates) {
  std::vector<EpisodeMetrics> eps;
  for (int k = 0; k < 100; ++k) {
    eps.push_back(MakeEpisode(k < 90 ? Outcome::kSuccess : Outcome::kCollision, 40, 0.3));
  }
  const EvalRow r = Summarize("Y", 7, eps);
  EXPECT_DOUBLE_EQ(r.success, 0.9);
  EXPECT_NEAR(r.success_ci, 0.0595683, 1e-6);
  EXPECT_NEAR(r.collision_ci, 0.0595683, 1e-6);
  EXPECT_DOUBLE_EQ(r.timeout, 0.0);
  EXPECT_NEAR(r.timeout_ci, 0.0184967, 1e-6);  // Wilson stays > 0 at a zero rate
  EXPECT_DOUBLE_EQ(r.nav_time, 10.0);
  EXPECT_NEAR(r.nav_time_ci, 0.0, 1e-12);  // identical episodes
  EXPECT_NEAR(r.afe, 0.3, 1e-12);
}

TEST(Evaluation, NoSuccessGivesUndefinedMeans) {
  const EvalRow r = Summarize("Z", 9, {MakeEpisode(Outcome::kCollision, 5, 0.2)});
  EXPECT_DOUBLE_EQ(r.collision, 1.0);
  EXPECT_TRUE(std::isnan(r.nav_time));
  EXPECT_TRUE(std::isnan(r.afe));
  const EvalRow one = Summarize("W", 9, {MakeEpisode(Outcome::kSuccess, 5, 0.2)});
  EXPECT_DOUBLE_EQ(one.nav_time, 1.25);
  EXPECT_TRUE(std::isnan(one.nav_time_ci));  // a CI over one episode is undefined
}

TEST(Evaluation, StudentT) {
  EXPECT_NEAR(StudentT95(1), 12.706, 1e-3);
  EXPECT_NEAR(StudentT95(10), 2.228, 1e-3);
  EXPECT_NEAR(StudentT95(40), 2.0211, 1e-4);
  EXPECT_NEAR(StudentT95(100), 1.9840, 1e-4);
  EXPECT_NEAR(StudentT95(1000000), 1.95996, 1e-4);
  for (int d = 1; d < 200; ++d) EXPECT_GT(StudentT95(d), StudentT95(d + 1)) << d;
}

TEST(Evaluation, MeansOverTenSuccessesOrMoreKeepTheirCi) {
  std::vector<EpisodeMetrics> eps;
  for (int k = 0; k < 12; ++k) eps.push_back(MakeEpisode(Outcome::kSuccess, 40 + k, 0.3));
  const std::string md = Lines(MarkdownTable({Summarize("A", 5, eps)}))[2];
  EXPECT_EQ(md.find("(n "), std::string::npos) << md;
  EXPECT_NE(md.find("| 11.38 ± 0.57 | 0.300 ± 0.000 |"), std::string::npos) << md;
}

TEST(Evaluation, MarkdownAndCsvContainTheRows) {
  const std::vector<EvalRow> rows = {Summarize("CEMRRL", 5, MakeFour()),
                                     Summarize("MR, SAC", 7, {MakeEpisode(Outcome::kCollision, 5, 0)})};
  const std::vector<std::string> md = Lines(MarkdownTable(rows));
  ASSERT_EQ(md.size(), 4u);
  EXPECT_NE(md[0].find("success %"), std::string::npos);
  EXPECT_NE(md[0].find("AFE m"), std::string::npos);
  // Two successes: the means over them give their n, not a meaningless CI.
  EXPECT_EQ(md[2], "| CEMRRL | 5 | 4 | 50.0 ± 35.0 | 25.0 ± 32.7 | 25.0 ± 32.7 | 7.50 (n 2) | "
                   "0.667 (n 2) |")
      << md[2];
  EXPECT_NE(md[3].find("| 100.0 ± "), std::string::npos) << md[3];
  EXPECT_NE(md[3].find("| – | – |"), std::string::npos) << md[3];  // no successes
  const std::vector<std::string> csv = Lines(CsvTable(rows));
  ASSERT_EQ(csv.size(), 3u);
  EXPECT_EQ(csv[0].rfind("method,humans,episodes,success_pct,success_pct_ci95", 0), 0u);
  EXPECT_EQ(csv[1].rfind("CEMRRL,5,4,50,34.9961,25,", 0), 0u) << csv[1];
  EXPECT_EQ(csv[2].rfind("\"MR, SAC\",7,1,0,", 0), 0u) << csv[2];
  EXPECT_NE(csv[2].find(",nan,nan,nan,nan"), std::string::npos) << csv[2];
}

// Three seeds of one method: each figure is the mean of the seeds' figures, its CI the t
// half-width across them (2 dof: 4.303); a seed without successes is left out of nav time.
TEST(Evaluation, AcrossSeedsMeansTheSeedsWithATCi) {
  EvalRow a, b, c;
  a.humans = b.humans = c.humans = 5;
  a.episodes = b.episodes = c.episodes = 10;
  a.success = 0.5, b.success = 0.7, c.success = 0.9;
  a.successes = 5, b.successes = 7, c.successes = 9;
  a.nav_time = 10, b.nav_time = 12, c.nav_time = std::numeric_limits<double>::quiet_NaN();
  const EvalRow r = AcrossSeeds("MR-SAC", {a, b, c});
  EXPECT_EQ(r.seeds, 3);
  EXPECT_EQ(r.episodes, 10);
  EXPECT_EQ(r.successes, 21);
  EXPECT_NEAR(r.success, 0.7, 1e-12);
  EXPECT_NEAR(r.success_ci, 4.303 * 0.2 / std::sqrt(3.0), 1e-9);  // sd 0.2 across seeds
  EXPECT_NEAR(r.nav_time, 11.0, 1e-12);
  EXPECT_NEAR(r.nav_time_ci, 12.706 * std::sqrt(2.0) / std::sqrt(2.0), 1e-9);
  const std::vector<std::string> md = Lines(MarkdownTable({r}));
  EXPECT_EQ(md[2].rfind("| MR-SAC, 3 seeds | 5 | 10 | 70.0 ± 49.7 |", 0), 0u) << md[2];
  EXPECT_NE(Lines(CsvTable({r}))[1].find(",3"), std::string::npos);
  EvalRow other = a;
  other.humans = 7;
  EXPECT_DEATH(AcrossSeeds("MR-SAC", {a, other}), "mixes");
}

TEST(Evaluation, SeedSchemeIsDisjointFromTrainingAndDistinct) {
  EXPECT_EQ(EvalSeed(5), 1'005'000'000u);
  EXPECT_GE(EvalSeed(0), kEvalSeedBase);
  EXPECT_GE(EvalSeed(7) - EvalSeed(5), 1000u);  // 1000 episodes at 5 never reach 7's seeds
}

TEST(Evaluation, RunEpisodesIsReproducibleAndEpisodeDependsOnItsSeedOnly) {
  Result<WorldModel> model = MakeScenario("circle_crossing(humans=5)");
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  // A fixed "drive straight, turn a little" policy.
  const auto policy = [](const Env&) {
    JointAction a;
    a.fill(0.0);
    for (int i = 0; i < kNumRobots; ++i) a[i * kActionDim] = 0.8, a[i * kActionDim + 1] = 0.05;
    return a;
  };
  std::vector<int> progress;
  const std::vector<EpisodeMetrics> a =
      RunEpisodes(*model, 6, 123, policy, [&](int done, int total) {
        EXPECT_EQ(total, 6);
        progress.push_back(done);
      });
  EXPECT_EQ(progress, (std::vector<int>{1, 2, 3, 4, 5, 6}));
  const std::vector<EpisodeMetrics> b = RunEpisodes(*model, 6, 123, policy);
  const std::vector<EpisodeMetrics> third = RunEpisodes(*model, 1, 125, policy);
  ASSERT_EQ(a.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    EXPECT_NE(a[k].outcome, Outcome::kRunning);
    EXPECT_EQ(a[k].steps, b[k].steps);
    EXPECT_EQ(a[k].afe, b[k].afe);
    EXPECT_EQ(a[k].min_separation, b[k].min_separation);
  }
  EXPECT_EQ(third[0].steps, a[2].steps);
  EXPECT_EQ(third[0].afe, a[2].afe);
  bool any_differs = false;
  for (int k = 1; k < 6; ++k) any_differs |= a[k].afe != a[0].afe;
  EXPECT_TRUE(any_differs);  // different seeds, different episodes
}

}  // namespace
}  // namespace cemrrl::sim
