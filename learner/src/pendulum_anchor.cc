#include "cemrrl/learner/pendulum_anchor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>

#include "cemrrl/base/check.h"
#include "cemrrl/learner/options.h"
#include "cemrrl/learner/sac.h"

namespace cemrrl::learner {
namespace {

constexpr double kMaxSpeed = 8.0, kMaxTorque = 2.0, kDt = 0.05, kG = 10.0;

uint64_t DeriveAnchorSeed(uint64_t seed, uint64_t stream) { return DeriveSeed(seed, 100 + stream); }

double AngleNormalize(double x) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double y = std::fmod(x + std::numbers::pi, kTwoPi);
  if (y < 0) y += kTwoPi;
  return y - std::numbers::pi;
}

// The anchor's replay: one row per team step (obs, action, reward, next obs of all three).
struct TeamReplay {
  static constexpr int kObs = kRobots * Pendulum::kObsDim;
  static constexpr int kRow = kObs + kJointAction + kRobots + kObs;
  explicit TeamReplay(int64_t capacity) : data(static_cast<size_t>(capacity) * kRow) {}
  float* row(int64_t i) { return data.data() + i * kRow; }
  std::vector<float> data;
  int64_t size = 0;
};

// A team of three pendulums with one Rng for their starts.
struct Team {
  std::array<Pendulum, kRobots> p;
  void Reset(Rng* rng) {
    for (Pendulum& q : p) q.Reset(rng);
  }
  void Observe(float* out) const {
    for (int r = 0; r < kRobots; ++r) p[r].Observe(out + r * Pendulum::kObsDim);
  }
};

void LoadPolicies(const MultiRobotSac& sac, std::array<std::unique_ptr<nn::Policy>, kRobots>* pi) {
  for (int r = 0; r < kRobots; ++r) {
    const auto& params = sac.agent(r).actor_params;
    const Status st = (*pi)[r]->LoadValues({params.values().data(),
                                            static_cast<size_t>(params.values().size())},
                                           params.fingerprint());
    CEMRRL_CHECK_MSG(st.ok(), "%s", st.ToString().c_str());
  }
}

// Deterministic returns of the current actors over `episodes` team episodes from `seed`.
PendulumEval Evaluate(std::array<std::unique_ptr<nn::Policy>, kRobots>& pi, uint64_t seed,
                      int episodes) {
  Rng rng(seed);
  Team team;
  std::array<float, kRobots * Pendulum::kObsDim> obs{};
  std::array<float, kActionDim> a{};
  PendulumEval e;
  e.min_return = 1e300;
  e.max_return = -1e300;
  double sum = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    team.Reset(&rng);
    std::array<double, kRobots> ret{};
    for (int t = 0; t < Pendulum::kEpisodeSteps; ++t) {
      team.Observe(obs.data());
      for (int r = 0; r < kRobots; ++r) {
        float lp = 0;
        pi[r]->Act({obs.data() + r * Pendulum::kObsDim, Pendulum::kObsDim}, nullptr, true, a, &lp);
        ret[r] += team.p[r].Step(a[0]);
      }
    }
    for (double v : ret) {
      sum += v;
      e.min_return = std::min(e.min_return, v);
      e.max_return = std::max(e.max_return, v);
    }
  }
  e.mean_return = sum / (episodes * kRobots);
  return e;
}

void FillBatch(TeamReplay& replay, Rng* rng, int b, Batch* batch) {
  constexpr int od = Pendulum::kObsDim;
  for (int k = 0; k < kRobots; ++k) {
    batch->obs[k].resize(od, b);
    batch->next_obs[k].resize(od, b);
  }
  batch->joint.setZero(1, b);  // unused by SAC; its width is the batch size
  batch->next_joint.setZero(1, b);
  batch->action.resize(kJointAction, b);
  batch->log_prob.setZero(kRobots, b);
  batch->reward.resize(kRobots, b);
  batch->r_int.setZero(b);
  batch->terminated.setZero(b);  // time limits bootstrap; the pendulum never terminates
  batch->success.setZero(b);
  batch->truncated.setZero(b);
  for (int j = 0; j < b; ++j) {
    const float* row = replay.row(static_cast<int64_t>(rng->UniformInt(replay.size)));
    for (int k = 0; k < kRobots; ++k) {
      for (int d = 0; d < od; ++d) {
        batch->obs[k](d, j) = row[k * od + d];
        batch->next_obs[k](d, j) = row[TeamReplay::kObs + kJointAction + kRobots + k * od + d];
      }
    }
    for (int a = 0; a < kJointAction; ++a) batch->action(a, j) = row[TeamReplay::kObs + a];
    for (int k = 0; k < kRobots; ++k) {
      batch->reward(k, j) = row[TeamReplay::kObs + kJointAction + k];
    }
  }
}

}  // namespace

void Pendulum::Reset(Rng* rng) {
  theta_ = rng->Uniform(-std::numbers::pi, std::numbers::pi);
  theta_dot_ = rng->Uniform(-1.0, 1.0);
}

double Pendulum::Step(double action) {
  const double u = kMaxTorque * std::clamp(action, -1.0, 1.0);
  const double th = AngleNormalize(theta_);
  const double cost = th * th + 0.1 * theta_dot_ * theta_dot_ + 0.001 * u * u;
  // m = l = 1: th_ddot = 3g/(2l) sin th + 3/(m l^2) u.
  theta_dot_ = std::clamp(theta_dot_ + (1.5 * kG * std::sin(theta_) + 3.0 * u) * kDt, -kMaxSpeed,
                          kMaxSpeed);
  theta_ += theta_dot_ * kDt;
  return -cost;
}

void Pendulum::Observe(float* out) const {
  out[0] = static_cast<float>(std::cos(theta_));
  out[1] = static_cast<float>(std::sin(theta_));
  out[2] = static_cast<float>(theta_dot_);
}

double RandomPendulumReturn(uint64_t seed, int episodes) {
  Rng rng(seed);
  Pendulum p;
  double sum = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    p.Reset(&rng);
    for (int t = 0; t < Pendulum::kEpisodeSteps; ++t) sum += p.Step(rng.Uniform(-1.0, 1.0));
  }
  return sum / episodes;
}

std::vector<PendulumEval> RunPendulumAnchor(const PendulumAnchorOptions& o,
                                            const std::function<void(const PendulumEval&)>& on_eval) {
  CEMRRL_CHECK(o.steps > 0 && o.batch_size > 0 && o.eval_every > 0 && o.eval_episodes > 0);
  SacOptions so;
  so.dims.obs_dim = Pendulum::kObsDim;
  so.dims.joint_dim = 1;
  so.actor_hidden = o.hidden;
  so.critic_hidden = o.hidden;
  so.gamma_step = o.gamma;
  so.tau = o.tau;
  so.initial_alpha = o.initial_alpha;
  so.target_entropy = o.target_entropy;
  so.seed = DeriveAnchorSeed(o.seed, 1);
  MultiRobotSac sac(so);
  std::array<std::unique_ptr<nn::Policy>, kRobots> pi;
  for (auto& p : pi) p = std::make_unique<nn::Policy>(sac.actor_config());
  LoadPolicies(sac, &pi);

  Rng env_rng(DeriveAnchorSeed(o.seed, 2)), act_rng(DeriveAnchorSeed(o.seed, 3));
  Rng replay_rng(DeriveAnchorSeed(o.seed, 4));
  const uint64_t eval_seed = DeriveAnchorSeed(o.seed, 5);  // the same starts at every evaluation
  TeamReplay replay(o.steps);
  Batch batch;
  Team team;
  team.Reset(&env_rng);
  int t = 0;
  const auto start = std::chrono::steady_clock::now();
  std::vector<PendulumEval> evals;
  auto evaluate = [&](int64_t step) {
    PendulumEval e = Evaluate(pi, eval_seed, o.eval_episodes);
    e.step = step;
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    evals.push_back(e);
    if (on_eval) on_eval(e);
  };
  evaluate(0);
  std::array<float, kActionDim> a{};
  for (int64_t step = 1; step <= o.steps; ++step) {
    float* row = replay.row(replay.size);
    team.Observe(row);
    for (int r = 0; r < kRobots; ++r) {
      if (step <= o.learning_starts) {
        for (float& x : a) x = static_cast<float>(act_rng.Uniform(-1.0, 1.0));
      } else {
        float lp = 0;
        pi[r]->Act({row + r * Pendulum::kObsDim, Pendulum::kObsDim}, &act_rng, false, a, &lp);
      }
      for (int k = 0; k < kActionDim; ++k) row[TeamReplay::kObs + r * kActionDim + k] = a[k];
      row[TeamReplay::kObs + kJointAction + r] = static_cast<float>(team.p[r].Step(a[0]));
    }
    team.Observe(row + TeamReplay::kObs + kJointAction + kRobots);
    ++replay.size;
    if (++t == Pendulum::kEpisodeSteps) {
      team.Reset(&env_rng);
      t = 0;
    }
    if (step >= o.learning_starts) {
      FillBatch(replay, &replay_rng, o.batch_size, &batch);
      sac.Update(batch, o.lr, 0.0);
      LoadPolicies(sac, &pi);
    }
    if (step % o.eval_every == 0) evaluate(step);
  }
  return evals;
}

}  // namespace cemrrl::learner
