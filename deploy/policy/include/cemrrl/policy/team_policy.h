// A trained team policy for deployment: the three robots' actor networks in one small,
// versioned, self-describing file (`cemrrl export` writes it), and deterministic inference
// a = tanh(mu(o)). Depends on nothing of the training system (no DDS, learner or protobuf):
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

class TeamPolicy {
 public:
  // Reads and checks a file: magic, format and observation-spec versions, header fields,
  // layer shapes, sizes and the checksum. On failure returns nullopt and sets *error to one
  // line naming the file and the problem (missing, truncated, damaged, unsupported).
  static std::optional<TeamPolicy> Load(const std::string& path, std::string* error);

  // Builds a policy from layers (robot-major) and header fields; Write stores it.
  TeamPolicy(std::array<std::vector<Layer>, kRobots> robots,
             std::map<std::string, std::string> header);
  // Writes the file (temporary + rename). False with *error on failure.
  bool Write(const std::string& path, std::string* error) const;

  int obs_dim() const { return robots_[0].front().in; }
  // Deterministic action of `robot` (0 = leader, 1, 2 = followers) for its observation
  // (obs_dim() values); each component in (-1, 1). Not thread-safe (scratch per object).
  std::array<float, kActionDim> Act(int robot, std::span<const float> observation);

  // Residual policies (residual_scale() > 0, docs/observation.md): Act gives a correction r,
  // and the robot's action is clip(controller + residual_scale · r, −1, 1), where controller
  // is the scripted formation controller's action for that robot, computed by the robot on
  // its own perception (the file's `controller` field names it). ActOnController does that
  // sum; for a plain policy it returns Act and ignores `controller`.
  double residual_scale() const { return residual_scale_; }
  // Gain of that controller's position filter in training (header residual_filter; 1: none).
  double residual_filter() const { return residual_filter_; }
  std::array<float, kActionDim> ActOnController(int robot, std::span<const float> observation,
                                                std::array<float, kActionDim> controller);

  // Every header field: format_version, observation_spec_version, obs_dim, action_dim,
  // activation, layers, action_mapping, v_max, w_max, time_step, kinematics, algorithm,
  // scenario, policy_version, source; residual files add residual_scale and controller.
  const std::map<std::string, std::string>& header() const { return header_; }
  const std::vector<Layer>& layers(int robot) const { return robots_.at(robot); }

 private:
  std::array<std::vector<Layer>, kRobots> robots_;
  std::map<std::string, std::string> header_;
  double residual_scale_ = 0.0;
  double residual_filter_ = 1.0;
  struct Scratch;  // activations, allocated and freed inside the library
  std::shared_ptr<Scratch> scratch_;
};

}  // namespace cemrrl::policy
