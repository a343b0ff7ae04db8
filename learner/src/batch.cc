#include "cemrrl/learner/batch.h"

#include <algorithm>

#include "cemrrl/base/check.h"

namespace cemrrl::learner {

RecordLayout::RecordLayout(const Dims& d) : dims(d) {
  int at = 0;
  auto take = [&at](int n) {
    const int offset = at;
    at += n;
    return offset;
  };
  obs = take(kRobots * d.obs_dim);
  joint = take(d.joint_dim);
  action = take(kJointAction);
  log_prob = take(kRobots);
  reward = take(kRobots);
  r_int = take(1);
  terminated = take(1);
  success = take(1);
  truncated = take(1);
  next_obs = take(kRobots * d.obs_dim);
  next_joint = take(d.joint_dim);
  size = at;
}

namespace {
void Put(std::span<float> out, int offset, std::span<const float> values) {
  std::copy(values.begin(), values.end(), out.begin() + offset);
}
void Get(std::span<const float> in, int offset, int n, std::vector<float>* out) {
  out->assign(in.begin() + offset, in.begin() + offset + n);
}
}  // namespace

void PackStep(const RecordLayout& l, const Step& s, std::span<float> out) {
  const int obs_n = kRobots * l.dims.obs_dim;
  CEMRRL_CHECK(static_cast<int>(out.size()) == l.size);
  CEMRRL_CHECK(static_cast<int>(s.obs.size()) == obs_n);
  CEMRRL_CHECK(static_cast<int>(s.next_obs.size()) == obs_n);
  CEMRRL_CHECK(static_cast<int>(s.joint.size()) == l.dims.joint_dim);
  CEMRRL_CHECK(static_cast<int>(s.next_joint.size()) == l.dims.joint_dim);
  Put(out, l.obs, s.obs);
  Put(out, l.joint, s.joint);
  Put(out, l.action, s.action);
  Put(out, l.log_prob, s.log_prob);
  Put(out, l.reward, s.reward);
  out[l.r_int] = s.r_int;
  out[l.terminated] = s.terminated ? 1.0f : 0.0f;
  out[l.success] = s.success ? 1.0f : 0.0f;
  out[l.truncated] = s.truncated ? 1.0f : 0.0f;
  Put(out, l.next_obs, s.next_obs);
  Put(out, l.next_joint, s.next_joint);
}

void UnpackStep(const RecordLayout& l, std::span<const float> in, Step* s) {
  CEMRRL_CHECK(static_cast<int>(in.size()) == l.size);
  const int obs_n = kRobots * l.dims.obs_dim;
  Get(in, l.obs, obs_n, &s->obs);
  Get(in, l.joint, l.dims.joint_dim, &s->joint);
  std::copy_n(in.begin() + l.action, kJointAction, s->action.begin());
  std::copy_n(in.begin() + l.log_prob, kRobots, s->log_prob.begin());
  std::copy_n(in.begin() + l.reward, kRobots, s->reward.begin());
  s->r_int = in[l.r_int];
  s->terminated = in[l.terminated] != 0.0f;
  s->success = in[l.success] != 0.0f;
  s->truncated = in[l.truncated] != 0.0f;
  Get(in, l.next_obs, obs_n, &s->next_obs);
  Get(in, l.next_joint, l.dims.joint_dim, &s->next_joint);
}

void GatherBatch(const RecordLayout& l, std::span<const std::span<const float>> records,
                 Batch* b) {
  const int n = static_cast<int>(records.size());
  const int od = l.dims.obs_dim, jd = l.dims.joint_dim;
  for (int r = 0; r < kRobots; ++r) {
    b->obs[r].resize(od, n);
    b->next_obs[r].resize(od, n);
  }
  b->joint.resize(jd, n);
  b->next_joint.resize(jd, n);
  b->action.resize(kJointAction, n);
  b->log_prob.resize(kRobots, n);
  b->reward.resize(kRobots, n);
  b->r_int.resize(1, n);
  b->terminated.resize(1, n);
  b->success.resize(1, n);
  b->truncated.resize(1, n);
  for (int c = 0; c < n; ++c) {
    const float* rec = records[c].data();
    for (int r = 0; r < kRobots; ++r) {
      std::copy_n(rec + l.obs + r * od, od, b->obs[r].col(c).data());
      std::copy_n(rec + l.next_obs + r * od, od, b->next_obs[r].col(c).data());
    }
    std::copy_n(rec + l.joint, jd, b->joint.col(c).data());
    std::copy_n(rec + l.next_joint, jd, b->next_joint.col(c).data());
    std::copy_n(rec + l.action, kJointAction, b->action.col(c).data());
    std::copy_n(rec + l.log_prob, kRobots, b->log_prob.col(c).data());
    std::copy_n(rec + l.reward, kRobots, b->reward.col(c).data());
    b->r_int(0, c) = rec[l.r_int];
    b->terminated(0, c) = rec[l.terminated];
    b->success(0, c) = rec[l.success];
    b->truncated(0, c) = rec[l.truncated];
  }
}

}  // namespace cemrrl::learner
