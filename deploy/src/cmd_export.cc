// `cemrrl export --checkpoint CKPT --out team.policy`: the three trained actors of a
// checkpoint (no critics, no replay) as one deployable file for the inference library
// (deploy/policy), with what a robot needs to use it in the header: the observation spec
// version, the layer shapes, the action mapping and the world's limits.
#include <cstdio>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/policy/team_policy.h"
#include "cli_util.h"
#include "command.h"
#include "eval_methods.h"

namespace cemrrl::deploy {
namespace {

struct ExportOptions {
  std::string checkpoint;
  std::string out = "team.policy";
};

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

Status Export(const ExportOptions& o) {
  CEMRRL_ASSIGN_OR_RETURN(proto::Checkpoint ck, idl::ReadCheckpoint(o.checkpoint));
  auto in_file = [&](const std::string& what) {
    return InvalidArgument("--checkpoint '" + o.checkpoint + "': " + what);
  };
  Result<learner::TrainOptions> trained = learner::MakeTrainOptions(ck.config());
  if (!trained.ok()) return in_file(trained.status().message());
  if (trained->value_based) {
    return in_file("an MR-Att-RL checkpoint: its policies are Q-networks over a discrete "
                   "action set, and the team policy file holds squashed-Gaussian MLP actors "
                   "only (evaluate it with `cemrrl eval --checkpoint`)");
  }
  if (trained->attention) {
    return in_file("an attention (-Att) policy; export writes MLP policies only for now");
  }
  Result<nn::PolicyWeights> w = learner::PolicyWeightsFromCheckpoint(ck, trained->actor);
  if (!w.ok()) return in_file(w.status().message());
  std::array<std::vector<policy::Layer>, policy::kRobots> robots;
  for (int r = 0; r < policy::kRobots; ++r) {
    nn::Policy p(trained->actor);
    CEMRRL_RETURN_IF_ERROR(p.LoadValues(w->robots[r], w->fingerprint));
    if (!p.params().values().allFinite()) {
      return in_file("robot " + std::to_string(r) + "'s policy has non-finite weights");
    }
    for (int l = 0;; ++l) {
      const std::string name = "actor.mlp.l" + std::to_string(l);
      const int wi = p.params().layout().Find(name + ".weight");
      if (wi < 0) break;
      const auto weight = p.params().value(wi);
      const auto bias = p.params().value(p.params().layout().Find(name + ".bias"));
      policy::Layer layer;
      layer.in = static_cast<int>(weight.cols());
      layer.out = static_cast<int>(weight.rows());
      layer.weight.assign(weight.data(), weight.data() + weight.size());  // column-major
      layer.bias.assign(bias.data(), bias.data() + bias.size());
      robots[r].push_back(std::move(layer));
    }
  }
  const sim::WorldModel& world = trained->world;
  std::map<std::string, std::string> header = {
      {"algorithm", MethodName(ck.config())},
      {"scenario", ck.config().scenario()},
      {"nearest_pedestrians", std::to_string(world.k_nearest)},
      {"policy_version", std::to_string(w->version)},
      {"source", o.checkpoint},
      {"kinematics", world.kinematics == sim::Kinematics::kUnicycle ? "unicycle" : "holonomic"},
      {"action_mapping",
       world.kinematics == sim::Kinematics::kUnicycle
           ? "v = a0 * v_max, w = a1 * w_max (each a in [-1, 1])"
           : "velocity = clip_norm((a0, a1) * holonomic_gain * v_max, v_max)"},
      {"v_max", Num(world.v_max)},
      {"w_max", Num(world.w_max)},
      {"holonomic_gain", Num(world.holonomic_gain)},
      {"time_step", Num(world.time_step)},
  };
  if (world.residual_scale > 0.0) {
    header["residual_scale"] = Num(world.residual_scale);
    header["residual_filter"] = Num(world.residual_filter);
    header["controller"] =
        "the ORCA formation controller (cemrrl::sim::FormationBaseline, default parameters) on "
        "the robot's own perception, positions filtered with gain residual_filter (1: none); "
        "action = clip(controller + residual_scale * output, -1, 1)";
  }
  policy::TeamPolicy team(std::move(robots), std::move(header));
  std::string error;
  if (!team.Write(o.out, &error)) return InvalidArgument(error);
  spdlog::info("exported {} (policy version {}, {} layers, obs_dim {}) to {}", o.checkpoint,
               w->version, team.layers(0).size(), team.obs_dim(), o.out);
  return OkStatus();
}

std::function<int()> SetUp(CLI::App* sub) {
  auto o = std::make_shared<ExportOptions>();
  sub->add_option("--checkpoint", o->checkpoint, "Checkpoint to export (its actors)")->required();
  sub->add_option("--out", o->out, "Team policy file to write")->capture_default_str();
  return [o] {
    const Status s = Export(*o);
    return s.ok() ? 0 : ReportError("export", s);
  };
}

const CommandRegistrar kReg{"export", "Write a checkpoint's policies as a deployable team policy file",
                            &SetUp};

}  // namespace
}  // namespace cemrrl::deploy
