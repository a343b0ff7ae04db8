// Scenario strings: parameters, presets, clear errors, and the conformance test every
// registered scenario runs (OpenSpiel style).
#include "cemrrl/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cemrrl/sim/env.h"

namespace cemrrl::sim {
namespace {

// The message must contain `sub` (prints it otherwise).
#define EXPECT_CONTAINS(s, sub) EXPECT_NE((s).find(sub), std::string::npos) << (s)

WorldModel MustMake(const std::string& spec) {
  Result<WorldModel> m = MakeScenario(spec);
  EXPECT_TRUE(m.ok()) << spec << ": " << m.status().ToString();
  return m.ok() ? *m : WorldModel{};
}

// "name(a=1)" + "b=2" -> "name(a=1,b=2)".
std::string WithParam(const std::string& spec, const std::string& kv) {
  return spec.substr(0, spec.size() - 1) + "," + kv + ")";
}

std::string ErrorOf(const std::string& spec) {
  Result<WorldModel> m = MakeScenario(spec);
  EXPECT_FALSE(m.ok()) << spec;
  return m.status().message();
}

TEST(ScenarioTest, RegistersTheBuiltins) {
  const std::vector<std::string> names = RegisteredScenarios();
  for (const char* n : {"circle_crossing", "open_field", "reversal", "sudden_stop"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
}

TEST(ScenarioTest, DefaultsAndParameters) {
  const WorldModel cc = MustMake("circle_crossing");
  EXPECT_EQ(cc.num_humans, 5);
  EXPECT_EQ(cc.profile, Profile::kPaper);
  EXPECT_EQ(cc.max_steps, 84);
  EXPECT_EQ(MustMake("open_field()").num_humans, 0);
  const WorldModel m = MustMake(
      " circle_crossing( humans = 7 , stop_ped=2, stop_at=3.0, kinematics=holonomic,"
      "randomize_layout=0, noise=0.1, k_nearest=3, circle_radius=4.5, formation1_x=1.25)");
  EXPECT_EQ(m.num_humans, 7);
  EXPECT_EQ(m.stop_ped, 2);
  EXPECT_DOUBLE_EQ(m.stop_at, 3.0);
  EXPECT_EQ(m.kinematics, Kinematics::kHolonomic);
  EXPECT_FALSE(m.randomize_layout);
  EXPECT_DOUBLE_EQ(m.obs_noise, 0.1);
  EXPECT_DOUBLE_EQ(m.action_noise, 0.1);
  EXPECT_EQ(m.k_nearest, 3);
  EXPECT_DOUBLE_EQ(m.circle_radius, 4.5);
  EXPECT_DOUBLE_EQ(m.formation_offsets[0].x, 1.25);
  EXPECT_DOUBLE_EQ(MustMake("circle_crossing(obs_noise=0.2)").action_noise, 0.05);
}

TEST(ScenarioTest, ProfilePresetFirstThenParameters) {
  const WorldModel ref = MustMake("circle_crossing(profile=reference)");
  EXPECT_EQ(ref.profile, Profile::kReference);
  EXPECT_EQ(ref.kinematics, Kinematics::kHolonomic);
  EXPECT_DOUBLE_EQ(ref.circle_radius, 3.3);
  EXPECT_DOUBLE_EQ(ref.obs_noise, 0.0);
  EXPECT_EQ(ref.max_steps, 81);
  EXPECT_DOUBLE_EQ(ref.rewards.success, 10.0);
  // Alphabetical order of keys must not matter: "circle_radius" < "profile".
  EXPECT_DOUBLE_EQ(MustMake("circle_crossing(profile=reference,circle_radius=4)").circle_radius,
                   4.0);
  EXPECT_EQ(MustMake("circle_crossing(time_limit=20)").max_steps, 80);
  EXPECT_EQ(MustMake("circle_crossing(time_limit=20,profile=reference)").max_steps, 81);
  EXPECT_EQ(MustMake("circle_crossing(time_limit=10,time_step=0.5)").max_steps, 20);
}

TEST(ScenarioTest, ErrorsSayWhatIsWrong) {
  std::string e = ErrorOf("foo(humans=3)");
  EXPECT_CONTAINS(e, "unknown scenario 'foo'");
  EXPECT_CONTAINS(e, "circle_crossing");
  EXPECT_CONTAINS(e, "open_field");
  e = ErrorOf("circle_crossing(hmans=3)");
  EXPECT_CONTAINS(e, "'hmans'");
  EXPECT_CONTAINS(e, "humans");
  EXPECT_CONTAINS(e, "stop_ped");
  EXPECT_CONTAINS(e, "time_limit");
  e = ErrorOf("circle_crossing(humans=abc)");
  EXPECT_CONTAINS(e, "humans");
  EXPECT_CONTAINS(e, "'abc'");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(profile=fancy)"), "'fancy'");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(kinematics=legs)"), "'legs'");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(randomize_layout=2)"), "randomize_layout");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=5"), "missing ')'");
  e = ErrorOf("circle_crossing(humans=5,stop_ped)");
  EXPECT_CONTAINS(e, "key=value");
  EXPECT_CONTAINS(e, "column 26");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=5)x"), "after ')'");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=5,humans=6)"), "twice");
  EXPECT_CONTAINS(ErrorOf("(humans=5)"), "missing scenario name");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=3,stop_ped=3)"), "stop_ped=3");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=-1)"), "humans=-1");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=5,humans_max=5)"), "humans_max=5");
  EXPECT_CONTAINS(ErrorOf("circle_crossing(humans=5,humans_max=99)"), "humans_max=99");
}

TEST(ScenarioTest, ASpecSplitsAndIsWrittenBackInKeyOrder) {
  Result<ScenarioSpec> s = ParseScenarioSpec("circle_crossing( stop_ped=0 ,humans=3)");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->name, "circle_crossing");
  EXPECT_EQ(s->params.at("humans"), "3");
  EXPECT_EQ(FormatScenarioSpec(*s), "circle_crossing(humans=3,stop_ped=0)");
  s->params.clear();
  EXPECT_EQ(FormatScenarioSpec(*s), "circle_crossing");
  EXPECT_FALSE(ParseScenarioSpec("circle_crossing(humans=3").ok());
}

TEST(ScenarioTest, AMixOfDensitiesDrawsEveryCountInItsRangeAndOnlyThose) {
  const WorldModel mix = MustMake("circle_crossing(humans=5,humans_max=9,profile=paper)");
  Env env(mix, 11);
  std::vector<int> seen(10, 0);
  for (int e = 0; e < 200; ++e) {
    if (e > 0) env.Reset();
    const size_t n = env.state().humans.size();
    ASSERT_GE(n, 5u);
    ASSERT_LE(n, 9u);
    ++seen[n];
    // Every pedestrian steps, whatever the count.
    env.Step(JointAction{});
    EXPECT_EQ(env.state().humans.size(), n);
  }
  for (int n = 5; n <= 9; ++n) EXPECT_GT(seen[n], 20) << n << " pedestrians";
  // Without a mix, the same seed's first world is the one it always was.
  Env fixed(MustMake("circle_crossing(humans=5,profile=paper)"), 11);
  EXPECT_EQ(fixed.state().humans.size(), 5u);
}

// Every parameter's value in `m`, as ScenarioParamValue writes it ("-" where none).
std::vector<std::string> AllValues(const WorldModel& m) {
  std::vector<std::string> out;
  for (const ScenarioParam& p : ScenarioParameters()) {
    Result<std::string> v = ScenarioParamValue(m, p.name);
    out.push_back(p.name + "=" + (v.ok() ? *v : "-"));
  }
  return out;
}

TEST(ScenarioTest, TheListedParametersAreExactlyTheAcceptedOnes) {
  std::vector<std::string> listed;
  for (const ScenarioParam& p : ScenarioParameters()) {
    EXPECT_FALSE(p.help.empty()) << p.name;
    EXPECT_EQ(p.help.find('\n'), std::string::npos) << p.name;
    listed.push_back(p.name);
  }
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(std::adjacent_find(listed.begin(), listed.end()), listed.end()) << "a name twice";
  std::string names;
  for (const std::string& n : listed) names += (names.empty() ? "" : ", ") + n;
  // The parser's own list of what it accepts.
  const std::string e = ErrorOf("circle_crossing(no_such_parameter=1)");
  EXPECT_EQ(e.substr(e.find("valid: ") + 7), names);
  for (const char* n : {"humans", "profile", "time_limit", "noise", "reward_success",
                        "formation2_y", "orca_max_neighbors", "k_nearest"}) {
    EXPECT_TRUE(std::binary_search(listed.begin(), listed.end(), std::string(n))) << n;
  }
}

TEST(ScenarioTest, ShownDefaultsRebuildTheSameModel) {
  for (const std::string& scenario : RegisteredScenarios()) {
    for (const char* profile : {"paper", "reference"}) {
      const std::string base = scenario + "(profile=" + profile + ")";
      const std::vector<std::string> defaults = AllValues(MustMake(base));
      for (const ScenarioParam& p : ScenarioParameters()) {
        if (p.name == "profile") continue;
        Result<std::string> v = ScenarioParamValue(MustMake(base), p.name);
        ASSERT_TRUE(v.ok()) << base << " " << p.name << ": " << v.status().ToString();
        const std::string spec = WithParam(base, p.name + "=" + *v);
        EXPECT_EQ(AllValues(MustMake(spec)), defaults) << spec;
      }
    }
  }
  const WorldModel m = MustMake("sudden_stop(profile=reference)");
  EXPECT_EQ(*ScenarioParamValue(m, "stop_ped"), "0");
  EXPECT_EQ(*ScenarioParamValue(m, "stop_at"), "2");
  EXPECT_EQ(*ScenarioParamValue(m, "time_limit"), "20");
  EXPECT_EQ(*ScenarioParamValue(m, "kinematics"), "holonomic");
  EXPECT_EQ(*ScenarioParamValue(MustMake("circle_crossing"), "time_limit"), "21");
  EXPECT_EQ(*ScenarioParamValue(MustMake("circle_crossing"), "w_max"), "1.5707963267948966");
  EXPECT_FALSE(ScenarioParamValue(MustMake("circle_crossing(obs_noise=0.2)"), "noise").ok());
  EXPECT_FALSE(ScenarioParamValue(m, "hmans").ok());
}

TEST(ScenarioTest, EveryScenarioHasADescription) {
  const std::vector<ScenarioInfo> info = RegisteredScenarioInfo();
  ASSERT_EQ(info.size(), RegisteredScenarios().size());
  for (const ScenarioInfo& s : info) EXPECT_FALSE(s.description.empty()) << s.name;
}

bool Finite(const Agent& a) {
  return IsFinite(a.position) && IsFinite(a.velocity) && std::isfinite(a.heading);
}

bool AllFinite(const std::vector<float>& v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

// Random actions for a few hundred steps on every registered scenario, both profiles.
void RunConformance(const std::string& spec) {
  SCOPED_TRACE(spec);
  const WorldModel model = MustMake(spec);
  Env env(model, 1234);
  Rng actions(99);
  std::vector<float> mlp(env.mlp_obs_dim()), att(env.attention_obs_dim()), joint(kJointDim);
  // ORCA agents that all reciprocate never overlap; next to a stopped pedestrian (who does
  // not take its half of the avoidance) ORCA overlaps by up to ~0.1 m (1000 episodes, 9 peds).
  double worst_overlap = 0.0, worst_overlap_stopped = 0.0;
  int episodes = 0;
  for (int t = 0; t < 400; ++t) {
    if (env.done()) {
      env.Reset();
      ++episodes;
    }
    JointAction a;
    for (double& x : a) x = actions.Uniform(-1.0, 1.0);
    const StepResult r = env.Step(a);
    ASSERT_FALSE(r.numerical_error);
    for (int i = 0; i < kNumRobots; ++i) {
      ASSERT_TRUE(std::isfinite(r.rewards[i]) && std::isfinite(r.d_min[i]));
      ASSERT_TRUE(Finite(env.state().robots[i]));
      env.MlpObs(i, mlp);
      env.AttentionObs(i, att);
      ASSERT_TRUE(AllFinite(mlp) && AllFinite(att));
    }
    env.JointObs(joint);
    ASSERT_TRUE(AllFinite(joint));
    const std::vector<Agent>& h = env.state().humans;
    ASSERT_EQ(static_cast<int>(h.size()), model.num_humans);
    for (size_t j = 0; j < h.size(); ++j) {
      ASSERT_TRUE(Finite(h[j]));
      for (size_t k = 0; k < j; ++k) {
        const double gap = Norm(h[j].position - h[k].position) - h[j].radius - h[k].radius;
        const bool stopped = env.state().human_stopped[j] || env.state().human_stopped[k];
        double& worst = stopped ? worst_overlap_stopped : worst_overlap;
        worst = std::max(worst, -gap);
      }
    }
  }
  EXPECT_GT(episodes, 0);
  EXPECT_LT(worst_overlap, 0.01) << "ORCA pedestrians overlapped";
  EXPECT_LT(worst_overlap_stopped, 0.15) << "pedestrians ran deep into a stopped one";
}

TEST(ScenarioTest, ConformanceOverEveryRegisteredScenario) {
  for (const std::string& name : RegisteredScenarios()) {
    RunConformance(name);
    RunConformance(name + "(profile=reference)");
  }
  RunConformance("circle_crossing(humans=9)");
  RunConformance("sudden_stop(humans=9,stop_at=1.0)");
}

}  // namespace
}  // namespace cemrrl::sim
