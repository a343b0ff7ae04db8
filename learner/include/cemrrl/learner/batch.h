// What the learners see of one environment step, how it is packed into a replay record,
// and a sampled mini-batch as [features, batch] matrices (cemrrl_nn's layout).
#pragma once

#include <array>
#include <span>
#include <vector>

#include "cemrrl/nn/experience.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::learner {

// The plain step record and its constants live in nn/experience.h (shared with the actor).
inline constexpr int kRobots = nn::kRobots;
inline constexpr int kActionDim = nn::kActionDim;  // per robot
inline constexpr int kJointAction = nn::kJointAction;
using nn::Step;
using nn::StepInfo;

// Sizes of one training problem (fixed for a run).
struct Dims {
  int obs_dim = 0;    // per-robot policy observation (MLP view, or attention view)
  int joint_dim = 0;  // joint observation of the intrinsic networks
  int att_rows = 0;   // attention: rows per observation (2 robots + N pedestrians); 0 = MLP
  int self_dim = 9;   // attention: leading self part of obs (docs/behaviour.md §4)
  int row_dim = 10;   // attention: width of one row
};

// Offsets of each field inside a flat replay record.
struct RecordLayout {
  explicit RecordLayout(const Dims& d);
  Dims dims;
  int obs = 0, joint = 0, action = 0, log_prob = 0, reward = 0, r_int = 0, terminated = 0,
      success = 0, truncated = 0, next_obs = 0, next_joint = 0;
  int size = 0;  // floats per record
};

// Packs a step into out (out.size() == layout.size).
void PackStep(const RecordLayout& layout, const Step& step, std::span<float> out);
// The inverse of PackStep.
void UnpackStep(const RecordLayout& layout, std::span<const float> record, Step* step);

// A mini-batch, one column per sampled transition.
struct Batch {
  std::array<nn::Matrix<float>, kRobots> obs;       // [obs_dim, B] per robot
  std::array<nn::Matrix<float>, kRobots> next_obs;  // [obs_dim, B] per robot
  nn::Matrix<float> joint, next_joint;              // [joint_dim, B]
  nn::Matrix<float> action;                         // [6, B]
  nn::Matrix<float> log_prob;                       // [3, B] behaviour log-probs
  nn::Matrix<float> reward;                         // [3, B] extrinsic
  nn::RowVector<float> r_int, terminated, success, truncated;  // [1, B]
  int size() const { return static_cast<int>(joint.cols()); }
};

// A mini-batch of teacher pairs (Demonstrations), one column per sampled step.
struct DemoBatch {
  std::array<nn::Matrix<float>, kRobots> obs;     // [obs_dim, B] per robot
  std::array<nn::Matrix<float>, kRobots> action;  // [kActionDim, B] per robot
  int size() const { return static_cast<int>(action[0].cols()); }
};

// Gathers the records into *batch (resized only when B or the layout changes).
void GatherBatch(const RecordLayout& layout, std::span<const std::span<const float>> records,
                 Batch* batch);

}  // namespace cemrrl::learner
