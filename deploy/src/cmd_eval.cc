// `cemrrl eval`: plays the paper's test episodes (circle crossing with 5 / 7 / 9
// pedestrians, disjoint test seeds, docs/behaviour.md §6) with one or more methods and prints the
// paper's table. Each method is a policy factory, so trained policies (--checkpoint) and
// the scripted baseline (--baseline) go through the same loop and land in one table.
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cemrrl/sim/baseline.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/scenario.h"
#include "cli_util.h"
#include "command.h"
#include "eval_methods.h"

namespace cemrrl::deploy {
namespace {

struct EvalOptions {
  bool baseline = false;
  std::string checkpoint;
  std::string policy;
  std::string scenario = "circle_crossing";  // humans= and profile= are appended
  std::string humans = "5,7,9";
  int episodes = 1000;
  std::string profile = "paper";
  uint64_t seed = sim::kEvalSeedBase;
  std::string out;
};

std::string CommandLine(const EvalOptions& o) {
  std::string s = "cemrrl eval";
  if (o.baseline) s += " --baseline";
  if (!o.checkpoint.empty()) s += " --checkpoint " + o.checkpoint;
  if (!o.policy.empty()) s += " --policy " + o.policy;
  s += " --scenario '" + o.scenario + "' --humans " + o.humans + " --episodes " + std::to_string(o.episodes) + " --profile " +
       o.profile + " --seed " + std::to_string(o.seed);
  return s;
}

Result<std::vector<EvalMethod>> CollectMethods(const EvalOptions& o) {
  std::vector<EvalMethod> methods;
  if (!o.checkpoint.empty()) {
    CEMRRL_ASSIGN_OR_RETURN(EvalMethod m, CheckpointMethod(o.checkpoint));
    methods.push_back(std::move(m));
  }
  if (!o.policy.empty()) {
    CEMRRL_ASSIGN_OR_RETURN(EvalMethod m, PolicyFileMethod(o.policy));
    methods.push_back(std::move(m));
  }
  if (o.baseline) methods.push_back(BaselineMethod());
  if (methods.empty()) {
    return InvalidArgument("nothing to evaluate: give --baseline, --checkpoint FILE and/or --policy FILE");
  }
  return methods;
}

// Plays every (method, pedestrian count) pair on the scenario; scenario h of a run seeded `seed` uses
// seeds seed + h·10⁶ + k, the same as sim::EvaluateBaseline, so rows are comparable.
Result<std::vector<sim::EvalRow>> Evaluate(const EvalOptions& o, const std::vector<int>& humans,
                                           const std::vector<sim::WorldModel>& models,
                                           std::vector<EvalMethod>& methods) {
  std::vector<sim::EvalRow> rows;
  const int total = o.episodes * static_cast<int>(humans.size() * methods.size());
  int done_before = 0;
  ProgressLine progress;
  for (EvalMethod& method : methods) {
    for (size_t i = 0; i < humans.size(); ++i) {
      const int h = humans[i];
      const sim::WorldModel& model = models[i];
      CEMRRL_ASSIGN_OR_RETURN(EvalPolicy policy, method.make(model));
      const uint64_t seed = o.seed + static_cast<uint64_t>(h) * sim::kEvalSeedsPerScenario;
      auto report = [&](int done, int) {
        const int all = done_before + done;
        const double rate = all / std::max(progress.elapsed_seconds(), 1e-9);
        progress.Update("eval " + method.name + " humans=" + std::to_string(h) + ": " +
                            std::to_string(all) + "/" + std::to_string(total) + " episodes, " +
                            FormatRate(rate) + " ep/s, ETA " + FormatDuration((total - all) / rate),
                        all == total);
      };
      const std::vector<sim::EpisodeMetrics> metrics =
          sim::RunEpisodes(model, o.episodes, seed, policy, report);
      done_before += o.episodes;
      rows.push_back(sim::Summarize(method.name, h, metrics));
    }
  }
  progress.Finish();
  return rows;
}

// Every pedestrian count's scenario, built before anything is played or written: a bad
// --scenario must not surface after the first count's thousand episodes.
Result<std::vector<sim::WorldModel>> EvalModels(const EvalOptions& o, const std::vector<int>& humans) {
  std::vector<sim::WorldModel> models;
  for (int h : humans) {
    const std::string spec = WithScenarioParam(
        WithScenarioParam(o.scenario, "humans=" + std::to_string(h)), "profile=" + o.profile);
    Result<sim::WorldModel> made = sim::MakeScenario(spec);
    if (!made.ok()) return InvalidArgument("--scenario '" + spec + "': " + made.status().message());
    models.push_back(*made);
  }
  return models;
}

int Run(const EvalOptions& o) {
  Result<std::vector<int>> humans = ParseIntList(o.humans, "--humans");
  if (!humans.ok()) return ReportError("eval", humans.status());
  if (o.episodes < 1) return ReportError("eval", InvalidArgument("--episodes must be >= 1"));
  Result<std::vector<sim::WorldModel>> models = EvalModels(o, *humans);
  if (!models.ok()) return ReportError("eval", models.status());
  if (!o.out.empty()) {
    if (Status s = EnsureWritableDir(o.out); !s.ok()) return ReportError("eval", s);
  }
  Result<std::vector<EvalMethod>> methods = CollectMethods(o);
  if (!methods.ok()) return ReportError("eval", methods.status());
  Result<std::vector<sim::EvalRow>> rows = Evaluate(o, *humans, *models, *methods);
  if (!rows.ok()) return ReportError("eval", rows.status());
  const std::string table = sim::MarkdownTable(*rows);
  std::fputs(table.c_str(), stdout);
  std::fflush(stdout);
  if (!o.out.empty()) {
    const std::string md = "<!-- " + CommandLine(o) + " -->\n\n" + table;
    Status s = WriteTextFile(o.out + "/eval.md", md);
    if (s.ok()) s = WriteTextFile(o.out + "/eval.csv", sim::CsvTable(*rows));
    if (!s.ok()) return ReportError("eval", s);
  }
  return 0;
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<EvalOptions>();
  sub->add_flag("--baseline", o->baseline, "Evaluate the scripted ORCA formation baseline");
  sub->add_option("--checkpoint", o->checkpoint,
                  "Evaluate the trained policies in this checkpoint (deterministic actions)");
  sub->add_option("--policy", o->policy,
                  "Evaluate an exported team policy (cemrrl export) through the deployable library");
  sub->add_option("--scenario", o->scenario,
                  "Scenario without humans/profile, e.g. sudden_stop or circle_crossing(stop_ped=0)")
      ->capture_default_str();
  sub->add_option("--humans", o->humans, "Comma-separated pedestrian counts")->capture_default_str();
  sub->add_option("--episodes", o->episodes, "Test episodes per pedestrian count")
      ->capture_default_str();
  sub->add_option("--profile", o->profile, "Environment profile: paper or reference")
      ->capture_default_str();
  sub->add_option("--seed", o->seed, "Base test seed (scenario h uses seed + h*1e6 + k)")
      ->capture_default_str();
  sub->add_option("--out", o->out, "Directory for eval.md and eval.csv (default: stdout only)");
  return [o] { return Run(*o); };
}

const CommandRegistrar kReg{"eval", "Evaluate the baseline and/or a trained policy (paper table)",
                            &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
