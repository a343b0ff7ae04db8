// `cemrrl export --checkpoint CKPT --out team.policy`: the three trained actors of a
// checkpoint (no critics, no replay) as one deployable file for the inference library
// (deploy/policy), with what a robot needs to use it in the header: the observation spec
// version, the layer shapes, the action mapping and the world's limits.
#include <cstdio>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "cemrrl/base/check.h"
#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/learner/checkpointing.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/nn/policy.h"
#include "cemrrl/policy/team_policy.h"
#include "cemrrl/run/util.h"
#include "command.h"
#include "cemrrl/run/eval_methods.h"

namespace cemrrl::deploy {

using run::MethodName;
using run::ReportError;
namespace {

struct ExportOptions {
  std::string checkpoint;
  std::string out = "team.policy";
};

std::string MlpLayer(int l) { return "actor.mlp.l" + std::to_string(l); }

// The named tensor of a trained actor, column-major as the policy file stores it.
std::vector<float> Values(const nn::ParamBuffer<float>& p, const std::string& name) {
  const int i = p.layout().Find(name);
  CEMRRL_CHECK_MSG(i >= 0, "%s not in the actor's layout", name.c_str());
  const auto v = p.value(i);
  return std::vector<float>(v.data(), v.data() + v.size());
}

policy::Layer LayerOf(const nn::ParamBuffer<float>& p, const std::string& name) {
  policy::Layer layer;
  const auto weight = p.value(p.layout().Find(name + ".weight"));
  layer.in = static_cast<int>(weight.cols());
  layer.out = static_cast<int>(weight.rows());
  layer.weight = Values(p, name + ".weight");
  layer.bias = Values(p, name + ".bias");
  return layer;
}

// The actor's encoder ("actor.enc.*", nn::AttentionEncoder's names).
policy::AttentionEncoder EncoderOf(const nn::ParamBuffer<float>& p, const nn::EncoderConfig& c) {
  const std::string e = "actor.enc";
  policy::AttentionEncoder enc;
  enc.self_dim = c.self_dim;
  enc.row_dim = c.row_dim;
  enc.heads = c.shape.heads;
  enc.embed = LayerOf(p, e + ".embed");
  enc.qkv = LayerOf(p, e + ".attn.in_proj");
  enc.out = LayerOf(p, e + ".attn.out_proj");
  enc.ffn1 = LayerOf(p, e + ".ffn1");
  enc.ffn2 = LayerOf(p, e + ".ffn2");
  enc.norm1_gain = Values(p, e + ".norm1.gain");
  enc.norm1_bias = Values(p, e + ".norm1.bias");
  enc.norm2_gain = Values(p, e + ".norm2.gain");
  enc.norm2_bias = Values(p, e + ".norm2.bias");
  return enc;
}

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
  if (trained->world.residual_mode != sim::ResidualMode::kAction) {
    // Its controller takes the policy's output inside its solve, which the policy library's
    // controller-plus-correction interface cannot express.
    return in_file(std::string("trained with residual_mode=") +
                   sim::ResidualModeName(trained->world.residual_mode) +
                   ", which policy files do not carry yet (only action); evaluate the "
                   "checkpoint itself (cemrrl eval --checkpoint)");
  }
  Result<nn::PolicyWeights> w = learner::PolicyWeightsFromCheckpoint(ck, trained->actor);
  if (!w.ok()) return in_file(w.status().message());
  std::array<std::vector<policy::Layer>, policy::kRobots> robots;
  std::array<policy::AttentionEncoder, policy::kRobots> encoders;
  for (int r = 0; r < policy::kRobots; ++r) {
    nn::Policy p(trained->actor);
    CEMRRL_RETURN_IF_ERROR(p.LoadValues(w->robots[r], w->fingerprint));
    if (!p.params().values().allFinite()) {
      return in_file("robot " + std::to_string(r) + "'s policy has non-finite weights");
    }
    for (int l = 0; p.params().layout().Find(MlpLayer(l) + ".weight") >= 0; ++l) {
      robots[r].push_back(LayerOf(p.params(), MlpLayer(l)));
    }
    if (trained->attention) encoders[r] = EncoderOf(p.params(), trained->actor.encoder);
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
    if (world.residual_filter < 1.0) {
      header["tracker_prediction"] = sim::TrackerPredictionName(world.tracker_prediction);
      header["tracker_self_along_heading"] = world.tracker_self_along_heading ? "true" : "false";
    }
    header["controller_full_avoidance"] = world.controller_full_avoidance ? "true" : "false";
    header["controller_human_margin"] = Num(world.controller_human_margin);
    header["controller"] =
        "the ORCA formation controller (cemrrl::sim::FormationBaseline, default parameters "
        "but its pedestrian margin controller_human_margin and, with "
        "controller_full_avoidance=true, all of avoiding a pedestrian taken by the robot) on "
        "the robot's own perception, positions filtered with gain residual_filter (1: none; "
        "prediction as tracker_prediction); "
        "action = clip(controller + residual_scale * output, -1, 1)";
  }
  if (world.perception_filter < 1.0) {
    header["perception_filter"] = Num(world.perception_filter);
    header["tracker_prediction"] = sim::TrackerPredictionName(world.tracker_prediction);
    header["tracker_self_along_heading"] = world.tracker_self_along_heading ? "true" : "false";
    header["tracker"] =
        "every perceived position: estimate = prediction + perception_filter * (measurement - "
        "prediction), prediction = last estimate's position + v * time_step, where v is the "
        "velocity measured a step earlier (tracker_prediction=last_velocity) or now "
        "(measured_velocity); velocities as measured, but with tracker_self_along_heading=true "
        "the robot's own measured velocity is first projected onto its current heading "
        "(h (h . v), h = (cos psi, sin psi)); restart from the measurement at each episode's "
        "first step";
  }
  if (trained->attention) {
    header["attention_rows"] = std::to_string(trained->actor.encoder.rows);
    header["nearest_pedestrians"] = "all (attention reads every perceived agent)";
  }
  policy::TeamPolicy team(std::move(robots), std::move(header),
                          trained->attention ? std::optional(encoders) : std::nullopt);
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
                            &SetUp,
                            "cemrrl export --checkpoint runs/r/checkpoints/best.ckpt --out team.policy"};

}  // namespace
}  // namespace cemrrl::deploy
