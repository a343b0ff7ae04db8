// `cemrrl bench sim`: single-thread simulator throughput with uniformly random actions
// (resets included, as an actor sees them) and the cost of building observations from
// the env's already-drawn perceptions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bench_suites.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/sim/env.h"
#include "cemrrl/sim/scenario.h"
#include "cemrrl/run/util.h"

namespace cemrrl::deploy {

using run::ParseIntList;
using run::ReportError;
namespace {

using Clock = std::chrono::steady_clock;

struct SimBenchOptions {
  std::string humans = "5,7,9";
  double seconds = 2.0;
  std::string profile = "paper";
};

struct SimBenchRow {
  int humans = 0;
  double steps_per_s = 0, episodes_per_s = 0;
  double mlp_ns = 0, attention_ns = 0, joint_ns = 0;  // per call, all 3 robots for the views
};

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

constexpr int kSegments = 5;  // the machine is shared: report the median segment

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Steps with uniformly random actions (resetting finished episodes) for `seconds`.
double StepFor(sim::Env& env, Rng& rng, double seconds, long* steps, long* episodes) {
  sim::JointAction action{};
  const Clock::time_point start = Clock::now();
  double elapsed = 0;
  while (elapsed < seconds) {
    for (int i = 0; i < 256; ++i) {
      for (double& a : action) a = rng.Uniform(-1.0, 1.0);
      env.Step(action);
      ++*steps;
      if (env.done()) {
        env.Reset();
        ++*episodes;
      }
    }
    elapsed = Seconds(start, Clock::now());
  }
  return elapsed;
}

// Env steps/s with random actions over `seconds` of wall time: median of kSegments.
void MeasureSteps(sim::Env& env, double seconds, SimBenchRow* row) {
  Rng rng(12345);
  std::vector<double> steps_rate, episode_rate;
  for (int s = 0; s < kSegments; ++s) {
    long steps = 0, episodes = 0;
    const double elapsed = StepFor(env, rng, seconds / kSegments, &steps, &episodes);
    steps_rate.push_back(steps / elapsed);
    episode_rate.push_back(episodes / elapsed);
  }
  row->steps_per_s = Median(steps_rate);
  row->episodes_per_s = Median(episode_rate);
}

// ns per `build()`: median over kSegments blocks of ~0.05 s each.
template <typename F>
double TimeNs(F&& build) {
  std::vector<double> ns;
  for (int s = 0; s < kSegments; ++s) {
    long reps = 0;
    const Clock::time_point start = Clock::now();
    double elapsed = 0;
    while (elapsed < 0.05) {
      for (int i = 0; i < 256; ++i) build();
      reps += 256;
      elapsed = Seconds(start, Clock::now());
    }
    ns.push_back(elapsed * 1e9 / reps);
  }
  return Median(ns);
}

void MeasureObservations(const sim::Env& env, SimBenchRow* row) {
  std::vector<float> mlp(env.mlp_obs_dim()), att(env.attention_obs_dim()), joint(sim::kJointDim);
  volatile float sink = 0;
  row->mlp_ns = TimeNs([&] {
    for (int r = 0; r < sim::kNumRobots; ++r) env.MlpObs(r, mlp);
    sink = sink + mlp[0];
  });
  row->attention_ns = TimeNs([&] {
    for (int r = 0; r < sim::kNumRobots; ++r) env.AttentionObs(r, att);
    sink = sink + att[0];
  });
  row->joint_ns = TimeNs([&] {
    env.JointObs(joint);
    sink = sink + joint[0];
  });
}

std::string Table(const std::vector<SimBenchRow>& rows) {
  std::string out =
      "| peds | env steps/s | µs/step | episodes/s | MLP obs ×3 robots, ns | attention obs ×3 "
      "robots, ns | joint obs, ns |\n|---:|---:|---:|---:|---:|---:|---:|\n";
  char buf[256];
  for (const SimBenchRow& r : rows) {
    std::snprintf(buf, sizeof(buf), "| %d | %.0f | %.2f | %.0f | %.0f | %.0f | %.0f |\n",
                  r.humans, r.steps_per_s, 1e6 / r.steps_per_s, r.episodes_per_s, r.mlp_ns,
                  r.attention_ns, r.joint_ns);
    out += buf;
  }
  return out;
}

int Run(const SimBenchOptions& o) {
  Result<std::vector<int>> humans = ParseIntList(o.humans, "--humans");
  if (!humans.ok()) return ReportError("bench sim", humans.status());
  if (!(o.seconds > 0)) return ReportError("bench sim", InvalidArgument("--seconds must be > 0"));
  std::vector<SimBenchRow> rows;
  for (int h : *humans) {
    const std::string spec = "circle_crossing(humans=" + std::to_string(h) + ",profile=" + o.profile + ")";
    Result<sim::WorldModel> model = sim::MakeScenario(spec);
    if (!model.ok()) return ReportError("bench sim", model.status());
    sim::Env env(*model, 1);
    SimBenchRow row;
    row.humans = h;
    MeasureSteps(env, o.seconds, &row);
    if (env.done()) env.Reset();
    MeasureObservations(env, &row);
    rows.push_back(row);
    std::fprintf(stderr, "bench sim: humans=%d done\n", h);
  }
  std::printf("`cemrrl bench sim --humans %s --seconds %g --profile %s` on %s, single thread, median of 5 segments\n\n%s",
              o.humans.c_str(), o.seconds, o.profile.c_str(), MachineDescription().c_str(),
              Table(rows).c_str());
  return 0;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<SimBenchOptions>();
  sub->add_option("--humans", o->humans, "Comma-separated pedestrian counts")->capture_default_str();
  sub->add_option("--seconds", o->seconds, "Wall time per pedestrian count")->capture_default_str();
  sub->add_option("--profile", o->profile, "Environment profile: paper or reference")
      ->capture_default_str();
  return [o] { return Run(*o); };
}

const BenchSuiteRegistrar kSuite{"sim", "Env steps/s with random actions, observation cost", &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
