// A trained team policy for deployment: the three robots' actor networks in one small,
// versioned, self-describing file (`cemrrl export` writes it), and deterministic inference
// a = tanh(mu(o)). The actors are MLPs, optionally behind an attention encoder (-Att). Depends on nothing of the training system (no DDS, learner or protobuf):
// feed each robot's observation (layout: docs/observation.md) and get its action in [-1, 1]^2,
// which the robot maps to a command as the file's `action_mapping` says.
//
//   std::string error;
//   std::optional<cemrrl::policy::TeamPolicy> team = cemrrl::policy::TeamPolicy::Load(path, &error);
//   if (!team) { log(error); return; }
//   std::array<float, 2> a = team->Act(robot, observation);
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cemrrl::policy {

inline constexpr int kFormatVersion = 1;
// A residual policy's file (header residual_scale > 0): its outputs are corrections to the
// robot's own controller, so a library that only knows version 1 must refuse it.
inline constexpr int kResidualFormatVersion = 2;
// An attention (-Att) policy's file, residual or not: it holds an encoder per robot before
// the MLP and reads a variable number of observation rows, which older readers cannot do.
inline constexpr int kAttentionFormatVersion = 3;
// Version of the observation layout (docs/observation.md); a robot that builds another one
// must not load the file.
inline constexpr int kObservationSpecVersion = 1;
inline constexpr int kRobots = 3;
inline constexpr int kActionDim = 2;

// One dense layer y = W x + b: W is [out, in], stored column-major (W(r, c) at c * out + r).
// Plain vectors, so the header has no Eigen: its allocation and alignment depend on compiler
// flags, and a caller built with other flags than the library must still link it safely.
struct Layer {
  int in = 0, out = 0;
  std::vector<float> weight;  // in * out
  std::vector<float> bias;    // out
};

// The encoder of an attention policy: one post-norm transformer block over the observation's
// rows, mean-pooled (docs/observation.md, "Attention policies"). The first self_dim values of
// the observation bypass it; the MLP reads [self ‖ pooled].
struct AttentionEncoder {
  int self_dim = 0;
  int row_dim = 0;
  int heads = 0;  // model width embed.out is split into heads of embed.out / heads
  Layer embed;    // row_dim → d, then ReLU
  Layer qkv;      // d → 3d: Q, K and V stacked
  Layer out;      // d → d: the heads' output projection
  Layer ffn1;     // d → f, then ReLU
  Layer ffn2;     // f → d
  std::vector<float> norm1_gain, norm1_bias, norm2_gain, norm2_bias;  // d each
};

class TeamPolicy {
 public:
  // Reads and checks a file: magic, format and observation-spec versions, header fields,
  // layer shapes, sizes and the checksum. On failure returns nullopt and sets *error to one
  // line naming the file and the problem (missing, truncated, damaged, unsupported).
  static std::optional<TeamPolicy> Load(const std::string& path, std::string* error);

  // Builds a policy from layers (robot-major) and header fields, with an attention encoder
  // per robot for a -Att policy; Write stores it (and checks the shapes).
  TeamPolicy(std::array<std::vector<Layer>, kRobots> robots,
             std::map<std::string, std::string> header,
             std::optional<std::array<AttentionEncoder, kRobots>> encoders = std::nullopt);
  // Writes the file (temporary + rename). False with *error on failure.
  bool Write(const std::string& path, std::string* error) const;

  // Observation size: an MLP policy reads exactly obs_dim() values. An attention policy
  // reads self_dim() + R · row_dim() for any R >= 1 rows (every agent the robot perceives);
  // obs_dim() is then the size it was trained with.
  int obs_dim() const { return obs_dim_; }
  bool attention() const { return !encoders_.empty(); }
  int self_dim() const;
  int row_dim() const;
  // True when Act accepts an observation of n values.
  bool Reads(size_t n) const;
  // Deterministic action of `robot` (0 = leader, 1, 2 = followers) for its observation
  // (Reads(size) must hold); each component in (-1, 1). Not thread-safe (scratch per object).
  std::array<float, kActionDim> Act(int robot, std::span<const float> observation);

  // Residual policies (residual_scale() > 0, docs/observation.md): Act gives a correction r,
  // and the robot's action is clip(controller + residual_scale · r, −1, 1), where controller
  // is the scripted formation controller's action for that robot, computed by the robot on
  // its own perception (the file's `controller` field names it). ActOnController does that
  // sum; for a plain policy it returns Act and ignores `controller`.
  double residual_scale() const { return residual_scale_; }
  // Gain of that controller's position filter in training (header residual_filter; 1: none).
  double residual_filter() const { return residual_filter_; }
  // Any policy: the gain of the position tracker whose estimates it was trained on (header
  // perception_filter; 1: the raw perception). Feed it that tracker's estimates, and give a
  // residual policy's controller the same estimates (docs/observation.md, "Tracking").
  double perception_filter() const { return perception_filter_; }
  // How those filters predicted an agent one step on (header tracker_prediction):
  // "last_velocity", by the velocity measured a step earlier (the default of files without
  // the field), or "measured_velocity", by the velocity measured now. Load refuses others.
  const std::string& tracker_prediction() const { return tracker_prediction_; }
  // Whether those filters took the robot's own velocity along its current heading (header
  // tracker_self_along_heading; files without it: false). Load refuses values but true, false.
  bool tracker_self_along_heading() const { return tracker_self_along_heading_; }
  // A residual policy's controller (headers controller_full_avoidance, controller_human_margin;
  // files without them had the paper's: false, 0.3 m): whether the robot takes all of
  // avoiding a pedestrian, and the clearance its solve adds to pedestrians.
  bool controller_full_avoidance() const { return controller_full_avoidance_; }
  double controller_human_margin() const { return controller_human_margin_; }
  std::array<float, kActionDim> ActOnController(int robot, std::span<const float> observation,
                                                std::array<float, kActionDim> controller);

  // Every header field: format_version, observation_spec_version, obs_dim, action_dim,
  // activation, layers, action_mapping, v_max, w_max, time_step, kinematics, algorithm,
  // scenario, policy_version, source; residual files add residual_scale, controller,
  // controller_full_avoidance and controller_human_margin, files trained on tracked
  // perceptions perception_filter and tracker, files whose filters predict by the measured
  // velocity tracker_prediction=measured_velocity, tracked files tracker_self_along_heading,
  // attention files encoder=attention and attention_{self_dim,row_dim,model_dim,heads,ffn_dim}.
  const std::map<std::string, std::string>& header() const { return header_; }
  const std::vector<Layer>& layers(int robot) const { return robots_.at(robot); }

 private:
  // Writes [self ‖ pooled encoder output] of the observation into the scratch's features.
  void Encode(int robot, std::span<const float> observation);

  std::array<std::vector<Layer>, kRobots> robots_;
  std::vector<AttentionEncoder> encoders_;  // empty, or one per robot
  std::map<std::string, std::string> header_;
  int obs_dim_ = 0;
  double residual_scale_ = 0.0;
  double residual_filter_ = 1.0;
  double perception_filter_ = 1.0;
  std::string tracker_prediction_ = "last_velocity";
  bool tracker_self_along_heading_ = false;
  bool controller_full_avoidance_ = false;
  double controller_human_margin_ = 0.3;
  struct Scratch;  // activations, allocated and freed inside the library
  std::shared_ptr<Scratch> scratch_;
};

}  // namespace cemrrl::policy
