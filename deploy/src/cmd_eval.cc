// `cemrrl eval`: plays the paper's test episodes (circle crossing with 5 / 7 / 9
// pedestrians, disjoint test seeds, docs/behaviour.md §6) with one or more methods and prints the
// paper's table. Each method is a policy factory, so trained policies (--checkpoint) and
// the scripted baseline (--baseline) go through the same loop and land in one table.
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cemrrl/planner/team_planner.h"
#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/scenario.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "cemrrl/run/eval_methods.h"
#include "cemrrl/run/eval_table.h"

namespace cemrrl::deploy {

using run::BaselineMethod;
using run::BuildEvalModels;
using run::CheckpointMethod;
using run::EnsureWritableDir;
using run::EvalLegend;
using run::EvalMethod;
using run::EvalSpec;
using run::MeanOverSeeds;
using run::OracleMethod;
using run::ParseIntList;
using run::PerceivedBaselineMethod;
using run::PlannerMethod;
using run::PlayMethods;
using run::PolicyFileMethod;
using run::ReportError;
using run::RunFolderPolicy;
using run::TakeScenarioParam;
using run::WriteTextFile;
namespace {

struct EvalOptions {
  bool baseline = false;
  bool perceived_baseline = false;
  double perceived_filter = 1.0;
  std::string perceived_prediction = "last_velocity";
  bool perceived_self_along_heading = false;
  sim::BaselineParams controller;
  bool oracle = false;
  std::vector<std::string> planners;  // crowd models of perceived planners
  planner::PlannerParams planner;
  std::vector<std::string> checkpoints;
  std::vector<std::string> runs;
  std::string policy;
  EvalSpec spec;
  std::string humans = "5,7,9";
  bool humans_given = false, profile_given = false;  // on the command line
  std::string out;
  bool force = false;
};

std::string CommandLine(const EvalOptions& o) {
  std::string s = "cemrrl eval";
  if (o.baseline) s += " --baseline";
  if (o.perceived_baseline) s += " --perceived-baseline";
  if (o.perceived_filter != 1.0) s += " --perceived-filter " + std::to_string(o.perceived_filter);
  if (o.perceived_prediction != "last_velocity") {
    s += " --perceived-prediction " + o.perceived_prediction;
  }
  if (o.perceived_self_along_heading) s += " --perceived-self-along-heading";
  if (o.controller.full_avoidance_of_humans) s += " --controller-full-avoidance";
  if (o.controller.human_margin != sim::BaselineParams{}.human_margin) {
    s += " --controller-human-margin " + std::to_string(o.controller.human_margin);
  }
  if (o.oracle) s += " --oracle";
  for (const std::string& p : o.planners) s += " --planner " + p;
  if (o.oracle || !o.planners.empty()) {
    const planner::PlannerParams& p = o.planner;
    s += " --planner-horizon " + std::to_string(p.horizon) + " --planner-samples " +
         std::to_string(p.samples) + " --planner-iterations " + std::to_string(p.iterations) +
         " --planner-elites " + std::to_string(p.elites) + " --planner-clearance " +
         std::to_string(p.clearance) + " --planner-formation-cost " +
         std::to_string(p.formation_cost);
  }
  for (const std::string& c : o.checkpoints) s += " --checkpoint " + c;
  for (const std::string& r : o.runs) s += " --runs " + r;
  if (!o.policy.empty()) s += " --policy " + o.policy;
  s += " --scenario '" + o.spec.scenario + "' --humans " + o.humans + " --episodes " +
       std::to_string(o.spec.episodes) + " --profile " + o.spec.profile + " --seed " +
       std::to_string(o.spec.seed);
  return s;
}

// The methods to play and, per method, where it came from (the per-seed table's labels).
Result<std::vector<EvalMethod>> CollectMethods(const EvalOptions& o,
                                               std::vector<std::string>* sources) {
  std::vector<std::string> checkpoints = o.checkpoints;
  for (const std::string& run : o.runs) {
    CEMRRL_ASSIGN_OR_RETURN(std::string c, RunFolderPolicy(run));
    checkpoints.push_back(std::move(c));
  }
  std::vector<EvalMethod> methods;
  for (const std::string& c : checkpoints) {
    CEMRRL_ASSIGN_OR_RETURN(EvalMethod m, CheckpointMethod(c));
    methods.push_back(std::move(m));
    sources->push_back(c);
  }
  if (!o.policy.empty()) {
    CEMRRL_ASSIGN_OR_RETURN(EvalMethod m, PolicyFileMethod(o.policy));
    methods.push_back(std::move(m));
    sources->push_back(o.policy);
  }
  if (o.baseline) {
    methods.push_back(BaselineMethod(o.controller));
    sources->push_back("scripted");
  }
  const std::optional<sim::TrackerPrediction> prediction =
      sim::TrackerPredictionFromName(o.perceived_prediction);
  if (!prediction) {
    return InvalidArgument("--perceived-prediction '" + o.perceived_prediction +
                           "' is neither last_velocity nor measured_velocity");
  }
  if (o.perceived_self_along_heading && o.perceived_filter == 1.0) {
    return InvalidArgument("--perceived-self-along-heading is a way of the controller's "
                           "filter to track the robot: it needs --perceived-filter < 1");
  }
  const sim::TrackerSettings tracker{o.perceived_filter, *prediction,
                                     o.perceived_self_along_heading};
  if (o.perceived_baseline) {
    methods.push_back(PerceivedBaselineMethod(tracker, o.controller));
    sources->push_back("scripted, perceived");
  }
  if (o.oracle || !o.planners.empty()) {
    CEMRRL_RETURN_IF_ERROR(planner::ValidatePlannerParams(o.planner));
  }
  if (o.oracle) {
    methods.push_back(OracleMethod(o.planner));
    sources->push_back("planner, privileged");
  }
  for (const std::string& name : o.planners) {
    planner::CrowdModel crowd;
    if (name == "cv" || name == "constant_velocity") {
      crowd = planner::CrowdModel::kConstantVelocity;
    } else if (name == "orca") {
      crowd = planner::CrowdModel::kOrca;
    } else {
      return InvalidArgument("--planner '" + name + "': the crowd model is cv or orca");
    }
    methods.push_back(PlannerMethod(o.planner, crowd, tracker));
    sources->push_back("planner, perceived");
  }
  if (sim::ChangesTheController(o.controller) && !o.baseline && !o.perceived_baseline) {
    // A trained residual policy brings its own controller (its scenario's controller_*).
    return InvalidArgument("--controller-full-avoidance and --controller-human-margin change "
                           "the scripted controller of --baseline and --perceived-baseline; "
                           "give one of those");
  }
  if (methods.empty()) {
    return InvalidArgument("nothing to evaluate: give --baseline, --perceived-baseline, "
                           "--oracle, --planner cv|orca, --checkpoint FILE, --runs DIR and/or "
                           "--policy FILE");
  }
  return methods;
}

// The spec's own humans= and profile= (the one scenario grammar of every command) stand for
// --humans and --profile; a flag given as well must agree.
Status TakeSpecFlags(EvalOptions* o) {
  const std::string spec = o->spec.scenario;
  const std::optional<std::string> humans = TakeScenarioParam(&o->spec.scenario, "humans");
  if (humans) {
    if (o->humans_given && o->humans != *humans) {
      return InvalidArgument("--scenario '" + spec + "' says humans=" + *humans +
                             " and --humans " + o->humans + ": give the count once");
    }
    o->humans = *humans;
  }
  const std::optional<std::string> profile = TakeScenarioParam(&o->spec.scenario, "profile");
  if (profile) {
    if (o->profile_given && o->spec.profile != *profile) {
      return InvalidArgument("--scenario '" + spec + "' says profile=" + *profile +
                             " and --profile " + o->spec.profile + ": give it once");
    }
    o->spec.profile = *profile;
  }
  return OkStatus();
}

int Run(EvalOptions o) {
  if (Status s = TakeSpecFlags(&o); !s.ok()) return ReportError("eval", s);
  Result<std::vector<int>> humans = ParseIntList(o.humans, "--humans");
  if (!humans.ok()) return ReportError("eval", humans.status());
  o.spec.humans = *humans;
  if (o.spec.episodes < 1) return ReportError("eval", InvalidArgument("--episodes must be >= 1"));
  Result<std::vector<sim::WorldModel>> models = BuildEvalModels(o.spec);
  if (!models.ok()) {
    return ReportError("eval", InvalidArgument("--scenario: " + models.status().message()));
  }
  if (!o.out.empty()) {
    if (Status s = EnsureWritableDir(o.out); !s.ok()) return ReportError("eval", s);
    // An earlier table is a result someone may cite; replacing it takes a decision.
    if (std::filesystem::exists(o.out + "/eval.md") && !o.force) {
      return ReportError("eval", InvalidArgument("--out " + o.out + " already holds an eval.md "
                                                 "(an earlier table): give another directory, "
                                                 "or --force to replace it"));
    }
  }
  std::vector<std::string> sources;
  Result<std::vector<EvalMethod>> methods = CollectMethods(o, &sources);
  if (!methods.ok()) return ReportError("eval", methods.status());
  Result<std::vector<sim::EvalRow>> rows = PlayMethods(o.spec, *models, *methods, true);
  if (!rows.ok()) return ReportError("eval", rows.status());
  const std::vector<sim::EvalRow> table_rows = MeanOverSeeds(*rows);
  const bool over_seeds = table_rows.size() < rows->size();
  std::string table = sim::MarkdownTable(table_rows) + "\n" + EvalLegend(over_seeds);
  std::string per_seed;
  if (over_seeds) {
    // Every seed's own row too, labelled by its checkpoint, so the spread is visible.
    std::vector<sim::EvalRow> labelled = *rows;
    for (size_t i = 0; i < labelled.size(); ++i) {
      labelled[i].method += " [" + sources[i / o.spec.humans.size()] + "]";
    }
    per_seed = sim::MarkdownTable(labelled);
    table += "\nPer seed:\n\n" + per_seed;
  }
  std::fputs(table.c_str(), stdout);
  std::fflush(stdout);
  if (!o.out.empty()) {
    const std::string md = "<!-- " + CommandLine(o) + " -->\n\n" + table;
    Status s = WriteTextFile(o.out + "/eval.md", md);
    if (s.ok()) s = WriteTextFile(o.out + "/eval.csv", sim::CsvTable(table_rows));
    if (s.ok() && over_seeds) s = WriteTextFile(o.out + "/eval-per-seed.csv", sim::CsvTable(*rows));
    if (!s.ok()) return ReportError("eval", s);
  }
  return 0;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<EvalOptions>();
  sub->add_flag("--baseline", o->baseline,
                "Evaluate the scripted ORCA formation baseline (privileged: the true state)");
  sub->add_flag("--perceived-baseline", o->perceived_baseline,
                "Evaluate the same controller run by each robot on its own noisy perception");
  sub->add_option("--perceived-filter", o->perceived_filter,
                  "Gain of that controller's position filter, in (0, 1] (1: none; see the "
                  "scenario parameter residual_filter)")
      ->check(CLI::Range(1e-9, 1.0))
      ->capture_default_str();
  sub->add_option("--perceived-prediction", o->perceived_prediction,
                  "How that filter predicts an agent one step on: last_velocity or "
                  "measured_velocity (see the scenario parameter tracker_prediction)")
      ->check(CLI::IsMember({"last_velocity", "measured_velocity"}))
      ->capture_default_str();
  sub->add_flag("--perceived-self-along-heading", o->perceived_self_along_heading,
                "That filter takes each robot's own velocity along the heading it faces now "
                "(see the scenario parameter tracker_self_along_heading)");
  sub->add_flag("--controller-full-avoidance", o->controller.full_avoidance_of_humans,
                "The scripted controller of --baseline and --perceived-baseline takes all of "
                "avoiding a pedestrian instead of ORCA's half (see the scenario parameter "
                "controller_full_avoidance)");
  sub->add_option("--controller-human-margin", o->controller.human_margin,
                  "The clearance (m) that controller's solve adds to pedestrians (see "
                  "controller_human_margin)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_flag("--oracle", o->oracle,
                "Evaluate the model-predictive team planner on the true state with the crowd's "
                "exact future (privileged: the ceiling)");
  sub->add_option("--planner", o->planners,
                  "Evaluate the same planner run by each robot on its own perception (tracked "
                  "with the --perceived-* flags), predicting the crowd with cv (constant "
                  "velocity) or orca (the simulator's crowd model); repeat for both");
  sub->add_option("--planner-horizon", o->planner.horizon, "Planned steps")->capture_default_str();
  sub->add_option("--planner-samples", o->planner.samples, "Sequences per CEM iteration")
      ->capture_default_str();
  sub->add_option("--planner-iterations", o->planner.iterations, "CEM iterations per step")
      ->capture_default_str();
  sub->add_option("--planner-elites", o->planner.elites, "Elite sequences per iteration")
      ->capture_default_str();
  sub->add_option("--planner-clearance", o->planner.clearance,
                  "Swept separation (m) below which the planner pays")
      ->capture_default_str();
  sub->add_option("--planner-formation-cost", o->planner.formation_cost,
                  "What the planner pays per metre of formation error per second (time costs 1)")
      ->capture_default_str();
  sub->add_option("--planner-collision-discount", o->planner.collision_discount,
                  "A contact k steps ahead costs the planner collision cost x this^k")
      ->capture_default_str();
  sub->add_option("--checkpoint", o->checkpoints,
                  "Evaluate the trained policies in this checkpoint (deterministic actions); "
                  "repeat it for several seeds of a method: the table gives their mean and the "
                  "CI across seeds");
  sub->add_option("--runs", o->runs,
                  "Run folders whose policies to evaluate (checkpoints/best.ckpt when the run "
                  "validated, else its newest checkpoint); several seeds of a method are "
                  "averaged as with --checkpoint");
  sub->add_option("--policy", o->policy,
                  "Evaluate an exported team policy (cemrrl export) through the deployable library");
  sub->add_option("--scenario", o->spec.scenario,
                  "Scenario spec as in every command, e.g. sudden_stop or "
                  "circle_crossing(humans=9,stop_ped=0); its humans= and profile= stand for "
                  "--humans and --profile (given both, they must agree)")
      ->capture_default_str();
  CLI::Option* humans_flag =
      sub->add_option("--humans", o->humans, "Comma-separated pedestrian counts")->capture_default_str();
  sub->add_option("--episodes", o->spec.episodes, "Test episodes per pedestrian count")
      ->capture_default_str();
  CLI::Option* profile_flag =
      sub->add_option("--profile", o->spec.profile, "Environment profile: paper or reference")
          ->capture_default_str();
  sub->add_option("--seed", o->spec.seed, "Base test seed (scenario h uses seed + h*1e6 + k)")
      ->capture_default_str();
  sub->add_option("--out", o->out, "Directory for eval.md and eval.csv (default: stdout only)");
  sub->add_flag("--force", o->force, "Replace the tables an earlier eval wrote into --out");
  return [o, humans_flag, profile_flag] {
    o->humans_given = humans_flag->count() > 0;
    o->profile_given = profile_flag->count() > 0;
    return Run(*o);
  };
}

const CommandRegistrar kReg{"eval", "Evaluate the baseline and/or a trained policy (paper table)",
                            &SetUp,
                            "cemrrl eval --policy deploy/policies/cemrrl-att-along-heading.policy --humans 5,7,9 --episodes 1000"};

}  // namespace
}  // namespace cemrrl::deploy
