#include "cemrrl/actor/rollout_actor.h"

#include <algorithm>
#include <span>

#include "cemrrl/base/check.h"
#include "cemrrl/sim/observation.h"

namespace cemrrl::actor {

RolloutActor::RolloutActor(ActorOptions options) : options_(std::move(options)) {
  CEMRRL_CHECK(options_.num_envs >= 1);
  const int k = options_.num_envs;
  envs_.reserve(k);
  slots_.resize(k);
  for (int e = 0; e < k; ++e) {
    envs_.push_back(std::make_unique<sim::Env>(options_.model, options_.env_seed + e));
    Slot& s = slots_[e];
    s.noise.Seed(DeriveSeed(options_.noise_seed, static_cast<uint64_t>(e)));
    for (int r = 0; r < nn::kRobots; ++r) {
      s.policies[r] = std::make_unique<nn::Policy>(options_.policy,
                                                   DeriveSeed(options_.noise_seed, 1000 + r));
    }
  }
  CEMRRL_CHECK_MSG(slots_[0].policies[0]->obs_dim() == obs_dim(),
                   "policy obs_dim %d != env view %d", slots_[0].policies[0]->obs_dim(),
                   obs_dim());
  obs_scratch_.resize(obs_dim());
}

int RolloutActor::obs_dim() const {
  const sim::Env& e = *envs_.front();
  return options_.attention_view ? e.attention_obs_dim() : e.mlp_obs_dim();
}

int RolloutActor::joint_dim() const { return sim::kJointDim; }

Status RolloutActor::SetWeights(const nn::PolicyWeights& w, bool allow_older) {
  const nn::Policy& p = *slots_[0].policies[0];
  CEMRRL_RETURN_IF_ERROR(nn::CheckFingerprint(p.fingerprint(), w.fingerprint, "policy weights"));
  for (int r = 0; r < nn::kRobots; ++r) {
    if (w.robots[r].size() != p.values().size()) {
      return InvalidArgument("policy weights: robot " + std::to_string(r) + " has " +
                             std::to_string(w.robots[r].size()) + " values, expected " +
                             std::to_string(p.values().size()));
    }
  }
  if (staged_ && w.version < staged_->version) {
    if (!allow_older) return OkStatus();  // stale: keep the newer
    for (Slot& s : slots_) s.force_swap = true;  // even where the version number matches
  }
  staged_ = std::make_shared<const nn::PolicyWeights>(w);
  return OkStatus();
}

void RolloutActor::MaybeSwap(int env) {
  Slot& s = slots_[env];
  if (!staged_ || (staged_->version == s.version && !s.force_swap)) return;
  s.force_swap = false;
  for (int r = 0; r < nn::kRobots; ++r) {
    const Status st = s.policies[r]->LoadValues(staged_->robots[r], staged_->fingerprint);
    CEMRRL_CHECK_MSG(st.ok(), "%s", st.ToString().c_str());  // checked in SetWeights
    s.policies[r]->SetVersion(staged_->version);  // MR-Att-RL's epsilon follows the version
  }
  s.version = staged_->version;
}

void RolloutActor::RestartAll() {
  staged_.reset();
  for (Slot& s : slots_) {
    s.needs_reset = true;
    s.in_episode = false;
    s.version = -1;
  }
}

void RolloutActor::BeginEpisode(int env) {
  Slot& s = slots_[env];
  if (s.needs_reset) envs_[env]->Reset();  // the first episode was started by the Env itself
  s.needs_reset = false;
  MaybeSwap(env);  // double buffer: the staged weights become active only here
  s.in_episode = true;
  s.episode = s.next_episode++;
  s.t = 0;
  s.first_version = std::max<int64_t>(s.version, 0);
}

void RolloutActor::Observe(int env, std::vector<float>* obs, std::vector<float>* joint) const {
  const sim::Env& e = *envs_[env];
  const int od = obs_dim();
  obs->resize(static_cast<size_t>(nn::kRobots) * od);
  for (int r = 0; r < nn::kRobots; ++r) {
    std::span<float> out(obs->data() + r * od, od);
    if (options_.attention_view) {
      e.AttentionObs(r, out);
    } else {
      e.MlpObs(r, out);
    }
  }
  joint->resize(sim::kJointDim);
  e.JointObs(*joint);
}

bool RolloutActor::StepEnv(int env, nn::Step* step, nn::StepInfo* info, EpisodeStats* ended) {
  Slot& s = slots_.at(env);
  if (!s.in_episode) BeginEpisode(env);
  if (options_.swap_at_step) MaybeSwap(env);
  sim::Env& e = *envs_[env];
  const int od = obs_dim();

  // Decentralised action selection: robot r's policy sees only its own o^r.
  Observe(env, &step->obs, &step->joint);
  sim::JointAction action{};
  for (int r = 0; r < nn::kRobots; ++r) {
    std::span<const float> o(step->obs.data() + r * od, od);
    float log_prob = 0.0f;
    s.policies[r]->Act(o, &s.noise, options_.deterministic, act_scratch_, &log_prob);
    for (int a = 0; a < nn::kActionDim; ++a) {
      step->action[r * nn::kActionDim + a] = act_scratch_[a];
      action[r * nn::kActionDim + a] = act_scratch_[a];
    }
    step->log_prob[r] = log_prob;
  }

  const sim::StepResult res = e.Step(action);
  for (int r = 0; r < nn::kRobots; ++r) step->reward[r] = static_cast<float>(res.rewards[r]);
  step->r_int = 0.0f;
  step->terminated = res.terminated;
  step->success = res.outcome == sim::Outcome::kSuccess;
  step->truncated = res.truncated;
  Observe(env, &step->next_obs, &step->next_joint);

  info->actor = options_.actor_id;
  info->env = env;
  info->episode = s.episode;
  info->t = s.t++;
  info->policy_version = std::max<int64_t>(s.version, 0);
  if (!e.done()) return false;

  s.in_episode = false;
  s.needs_reset = true;
  if (ended != nullptr) {
    ended->actor = options_.actor_id;
    ended->env = env;
    ended->episode = s.episode;
    ended->policy_version = s.first_version;
    ended->metrics = e.metrics();
  }
  return true;
}

}  // namespace cemrrl::actor
