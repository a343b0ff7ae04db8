#include "cemrrl/run/launcher_eval.h"

#include <algorithm>
#include <array>
#include <filesystem>
#include <memory>
#include <span>

#include "cemrrl/base/logging.h"
#include "cemrrl/learner/learner_checkpoint.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/sim/scenario.h"
#include "cemrrl/run/eval_methods.h"
#include "cemrrl/run/eval_table.h"

namespace cemrrl::run {
namespace fs = std::filesystem;

std::string NewestFileIn(const std::string& dir) {
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return "";
  std::string best;
  fs::file_time_type best_time{};
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    const std::string name = e.path().filename().string();
    if (name.empty() || name.front() == '.' || name.find(".tmp") != std::string::npos) continue;
    const fs::file_time_type t = e.last_write_time(ec);
    if (best.empty() || t > best_time) {
      best = e.path().string();
      best_time = t;
    }
  }
  return best;
}

namespace {

// The three robots' deterministic policies (a = tanh(mu); MR-Att-RL: greedy) from one
// weights sample.
struct WeightsPolicy {
  std::array<std::unique_ptr<nn::Policy>, nn::kRobots> robots;
  bool attention = false;
  std::vector<float> obs;
  std::array<float, nn::kActionDim> act{};
};

EvalMethod WeightsMethod(const proto::RunConfig& config, const learner::TrainOptions& train,
                         const idl::PolicyWeightsMsg& w) {
  EvalMethod m;
  m.name = std::string(MethodName(config)) + " (policy v" + std::to_string(w.version) + ")";
  m.make = [train, w](const sim::WorldModel& model) -> Result<EvalPolicy> {
    auto p = std::make_shared<WeightsPolicy>();
    p->attention = train.attention;
    const sim::Env probe(model, 0);
    const int dim = p->attention ? probe.attention_obs_dim() : probe.mlp_obs_dim();
    if (dim != train.dims.obs_dim) {
      return InvalidArgument("observation of " + std::to_string(dim) + " values, the policy takes " +
                             std::to_string(train.dims.obs_dim) + " (attention rows are fixed)");
    }
    for (int r = 0; r < nn::kRobots; ++r) {
      p->robots[r] = std::make_unique<nn::Policy>(train.actor);
      CEMRRL_RETURN_IF_ERROR(p->robots[r]->LoadValues(w.robot_params.at(r), w.architecture));
    }
    p->obs.resize(dim);
    return EvalPolicy([p](const sim::Env& env) {
      sim::JointAction action{};
      for (int r = 0; r < nn::kRobots; ++r) {
        if (p->attention) env.AttentionObs(r, p->obs); else env.MlpObs(r, p->obs);
        float log_prob = 0.0f;
        p->robots[r]->Act(p->obs, nullptr, /*deterministic=*/true, p->act, &log_prob);
        for (int a = 0; a < nn::kActionDim; ++a) action[r * nn::kActionDim + a] = p->act[a];
      }
      return action;
    });
  };
  return m;
}

Result<EvalMethod> ChooseMethod(const proto::RunConfig& config, const std::string& checkpoint_dir,
                                const std::optional<idl::PolicyWeightsMsg>& weights,
                                std::string* source) {
  // The newest checkpoint with the actor-critic part (split learners also write an
  // intrinsic-only one, which holds no policy).
  const Result<std::string> with_policy = learner::FindLearnerCheckpoint(checkpoint_dir, false, true);
  const std::string checkpoint = with_policy.ok() ? *with_policy : NewestFileIn(checkpoint_dir);
  if (!checkpoint.empty()) {
    Result<EvalMethod> m = CheckpointMethod(checkpoint);
    if (m.ok()) {
      *source = "checkpoint " + checkpoint;
      return m;
    }
    spdlog::warn("final checkpoint not evaluated ({}); using the last weights received",
                 m.status().message());
  }
  if (!weights) return Unavailable("no checkpoint and no policy weights were received");
  CEMRRL_ASSIGN_OR_RETURN(learner::TrainOptions train, learner::MakeTrainOptions(config));
  *source = "policy weights v" + std::to_string(weights->version) + " received over DDS";
  return WeightsMethod(config, train, *weights);
}

}  // namespace

EvalSpec FinalEvalSpec(const proto::RunConfig& config, int episodes) {
  EvalSpec spec;
  spec.scenario = ScenarioName(config.scenario());
  if (config.eval().humans_size() > 0) {
    spec.humans.assign(config.eval().humans().begin(), config.eval().humans().end());
  }
  spec.episodes = episodes;
  spec.profile = config.profile() == proto::RunConfig::REFERENCE ? "reference" : "paper";
  spec.seed = config.eval().seed_offset();
  return spec;
}

Result<std::vector<sim::WorldModel>> FinalEvalModels(const proto::RunConfig& config,
                                                     const EvalSpec& spec) {
  CEMRRL_ASSIGN_OR_RETURN(std::vector<sim::WorldModel> models, BuildEvalModels(spec));
  for (sim::WorldModel& m : models) m.k_nearest = config.networks().nearest_pedestrians();
  return models;
}

std::vector<EvalMethod> ReferenceMethods(const proto::RunConfig& config) {
  std::vector<EvalMethod> methods{BaselineMethod()};
  if (const std::string& shipped = config.eval().pretrained_policy(); !shipped.empty()) {
    Result<EvalMethod> m = PolicyFileMethod(shipped, "eval.pretrained_policy");
    if (m.ok()) {
      m->name = "pretrained " + m->name.substr(0, m->name.find(" (exported)"));
      methods.push_back(std::move(*m));
    } else {
      // Said in full, never dropped unannounced: the table just printed lacks its rows.
      spdlog::warn("{}; the table has no pretrained rows (a relative path is looked for from "
                   "the working folder, the config's folder and the folders above it)",
                   m.status().message());
    }
  }
  return methods;
}

void SortByPedestrians(std::vector<sim::EvalRow>* rows) {
  std::stable_sort(rows->begin(), rows->end(), [](const sim::EvalRow& a, const sim::EvalRow& b) {
    return a.humans < b.humans;
  });
}

Result<std::vector<sim::EvalRow>> EvaluateFinalPolicy(
    const proto::RunConfig& config, const std::string& checkpoint_dir,
    const std::optional<idl::PolicyWeightsMsg>& weights, int episodes, std::string* source) {
  CEMRRL_ASSIGN_OR_RETURN(EvalMethod trained, ChooseMethod(config, checkpoint_dir, weights, source));
  const EvalSpec spec = FinalEvalSpec(config, episodes);
  CEMRRL_ASSIGN_OR_RETURN(std::vector<sim::WorldModel> models, FinalEvalModels(config, spec));
  // Next to the trained policy, on the same test episodes: the scripted baseline, and the
  // shipped pretrained policy that a full training run gives, so a short run can be read.
  std::vector<EvalMethod> methods{std::move(trained)};
  for (EvalMethod& m : ReferenceMethods(config)) methods.push_back(std::move(m));
  CEMRRL_ASSIGN_OR_RETURN(std::vector<sim::EvalRow> rows,
                          PlayMethods(spec, models, methods, false, /*skip_unplayable=*/true));
  if (rows.empty()) return Unavailable("no pedestrian count of config.eval could be evaluated");
  SortByPedestrians(&rows);
  return rows;
}

}  // namespace cemrrl::run
