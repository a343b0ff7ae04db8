// `cemrrl render`: plays one episode of a scenario with a method and writes the
// paper-style trajectory figure (SVG). The unprecedented behaviours (a pedestrian that
// stops, one that turns back) are scenario parameters; the flags only append them.
#include <cstdio>
#include <memory>
#include <string>

#include "cemrrl/planner/crowd_forecast.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/scenario.h"
#include "cemrrl/sim/svg.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "cemrrl/run/eval_methods.h"

namespace cemrrl::deploy {

using run::BaselineMethod;
using run::CheckpointMethod;
using run::EvalMethod;
using run::EvalPolicy;
using run::OracleMethod;
using run::PlannerMethod;
using run::PolicyFileMethod;
using run::ReportError;
using run::WithScenarioParam;
using run::WriteTextFile;
namespace {

struct RenderOptions {
  bool baseline = false;
  bool oracle = false;
  std::string planner;  // crowd model of a perceived planner: cv or orca
  std::string checkpoint;
  std::string policy;  // an exported team policy file
  std::string scenario = "circle_crossing(humans=5)";
  uint64_t seed = 1;
  std::string out = "episode.svg";
  int stop_ped = -1;
  double stop_at = 2.0;
  int reverse_ped = -1;
  double reverse_at = 2.0;
};

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

std::string FullSpec(const RenderOptions& o) {
  std::string spec = o.scenario;
  if (o.stop_ped >= 0) {
    spec = WithScenarioParam(spec, "stop_ped=" + std::to_string(o.stop_ped));
    spec = WithScenarioParam(spec, "stop_at=" + Num(o.stop_at));
  }
  if (o.reverse_ped >= 0) {
    spec = WithScenarioParam(spec, "reverse_ped=" + std::to_string(o.reverse_ped));
    spec = WithScenarioParam(spec, "reverse_at=" + Num(o.reverse_at));
  }
  return spec;
}


int Run(const RenderOptions& o) {
  const std::string spec = FullSpec(o);
  Result<sim::WorldModel> model = sim::MakeScenario(spec);
  if (!model.ok()) {
    return ReportError("render", InvalidArgument("--scenario '" + spec + "': " +
                                                 model.status().message()));
  }
  const int given = o.baseline + o.oracle + !o.planner.empty() + !o.checkpoint.empty() +
                    !o.policy.empty();
  if (given != 1) {
    return ReportError("render", InvalidArgument("give exactly one of --baseline, --oracle, "
                                                 "--planner cv|orca, --checkpoint FILE, "
                                                 "--policy FILE"));
  }
  if (!o.planner.empty() && o.planner != "cv" && o.planner != "orca") {
    return ReportError("render", InvalidArgument("--planner '" + o.planner +
                                                 "': the crowd model is cv or orca"));
  }
  const planner::CrowdModel crowd =
      o.planner == "orca" ? planner::CrowdModel::kOrca : planner::CrowdModel::kConstantVelocity;
  Result<EvalMethod> method = o.baseline          ? Result<EvalMethod>(BaselineMethod())
                              : o.oracle          ? Result<EvalMethod>(OracleMethod({}))
                              : !o.planner.empty() ? Result<EvalMethod>(PlannerMethod({}, crowd))
                              : !o.policy.empty()  ? PolicyFileMethod(o.policy, "--policy")
                                                   : CheckpointMethod(o.checkpoint);
  if (!method.ok()) return ReportError("render", method.status());
  Result<EvalPolicy> policy = method->make(*model);
  if (!policy.ok()) return ReportError("render", policy.status());

  sim::Env env(*model, o.seed);  // seeds the Rng and resets: the episode depends on o.seed only
  sim::EpisodeRecord record;
  sim::AppendFrame(env.state(), &record);
  sim::AddScriptedEvents(*model, &record);
  while (!env.done()) {
    const sim::StepResult step = env.Step((*policy)(env));
    sim::AppendStep(env.state(), step, &record);
  }
  record.title = method->name;
  record.scenario = spec;
  record.seed = o.seed;
  record.outcome = env.metrics().outcome;
  char afe[48];
  std::snprintf(afe, sizeof(afe), "AFE %.3f m", env.metrics().afe);
  record.note = afe;
  if (Status s = WriteTextFile(o.out, sim::RenderEpisodeSvg(record)); !s.ok()) {
    return ReportError("render", InvalidArgument("--out '" + o.out + "': " + s.message()));
  }
  std::printf("%s: %s, %.2f s, AFE %.3f m, %zu frames\n", o.out.c_str(),
              sim::OutcomeName(env.metrics().outcome), env.metrics().nav_time, env.metrics().afe,
              record.frames.size());
  return 0;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<RenderOptions>();
  sub->add_flag("--baseline", o->baseline, "Drive the robots with the ORCA formation baseline");
  sub->add_flag("--oracle", o->oracle,
                "Drive them with the team planner on the true state (privileged; eval --oracle)");
  sub->add_option("--planner", o->planner,
                  "Drive them with each robot's planner on its own perception, the crowd "
                  "predicted by cv or orca (eval --planner)");
  sub->add_option("--checkpoint", o->checkpoint, "Drive them with a checkpoint's policies");
  sub->add_option("--policy", o->policy,
                  "Drive them with an exported team policy file, through the inference library "
                  "as a robot runs it (eval --policy)");
  sub->add_option("--scenario", o->scenario, "Scenario spec, e.g. circle_crossing(humans=5)")
      ->capture_default_str();
  sub->add_option("--seed", o->seed, "Episode seed")->capture_default_str();
  sub->add_option("--out", o->out, "Output SVG file")->capture_default_str();
  sub->add_option("--stop-ped", o->stop_ped, "Pedestrian index that stops suddenly (scenario stop_ped)");
  sub->add_option("--stop-at", o->stop_at, "Time it stops, s (stop_at)")->capture_default_str();
  sub->add_option("--reverse-ped", o->reverse_ped, "Pedestrian index that turns back (reverse_ped)");
  sub->add_option("--reverse-at", o->reverse_at, "Time it turns back, s (reverse_at)")
      ->capture_default_str();
  return [o] { return Run(*o); };
}

const CommandRegistrar kReg{"render", "Render one episode as an SVG trajectory figure", &SetUp,
                            "cemrrl render --oracle --scenario 'circle_crossing(humans=9)' --seed 3 --out ep.svg"};

}  // namespace
}  // namespace cemrrl::deploy
