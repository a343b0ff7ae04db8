#include "cemrrl/learner/options.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/learner/sac_nets.h"
#include "cemrrl/nn/squashed_gaussian.h"
#include "cemrrl/sim/evaluation.h"
#include "cemrrl/sim/observation.h"
#include "cemrrl/sim/scenario.h"

namespace cemrrl::learner {
namespace {

using proto::RunConfig;

Status FieldError(const std::string& field, const std::string& rule, const std::string& got) {
  return InvalidArgument("config field " + field + ": " + rule + ", got " + got);
}

template <typename T>
std::string Str(T v) {
  return std::to_string(v);
}


std::vector<int> Sizes(int in, const google::protobuf::RepeatedField<int32_t>& hidden,
                       std::vector<int> fallback, int out) {
  std::vector<int> s{in};
  if (hidden.empty()) {
    s.insert(s.end(), fallback.begin(), fallback.end());
  } else {
    s.insert(s.end(), hidden.begin(), hidden.end());
  }
  s.push_back(out);
  return s;
}

std::vector<int> Hidden(const google::protobuf::RepeatedField<int32_t>& h) {
  if (h.empty()) return {256, 256};
  return std::vector<int>(h.begin(), h.end());
}

Status CheckPositive(const std::string& field, int64_t v) {
  if (v <= 0) return FieldError(field, "must be > 0", Str(v));
  return OkStatus();
}

Status ValidateRanges(const RunConfig& c) {
  CEMRRL_RETURN_IF_ERROR(CheckPositive("sac.batch_size", c.sac().batch_size()));
  CEMRRL_RETURN_IF_ERROR(CheckPositive("sac.replay_capacity", c.sac().replay_capacity()));
  CEMRRL_RETURN_IF_ERROR(
      CheckPositive("sac.ac_updates_per_episode", c.sac().ac_updates_per_episode()));
  CEMRRL_RETURN_IF_ERROR(CheckPositive("intrinsic.batch_size", c.intrinsic().batch_size()));
  CEMRRL_RETURN_IF_ERROR(
      CheckPositive("intrinsic.replay_capacity", c.intrinsic().replay_capacity()));
  CEMRRL_RETURN_IF_ERROR(
      CheckPositive("intrinsic.steps_per_update", c.intrinsic().steps_per_update()));
  if (c.intrinsic().updates_per_step() < 0) {
    return FieldError("intrinsic.updates_per_step", "must be >= 0",
                      Str(c.intrinsic().updates_per_step()));
  }
  if (c.train().validation_episodes() < 0) {
    return FieldError("train.validation_episodes", "must be >= 0",
                      Str(c.train().validation_episodes()));
  }
  if (c.train().validation_episodes() > 0 &&
      c.train().validation_seed() < sim::kEvalSeedBase + sim::kEvalSeedsPerScenario * 1000 &&
      c.train().validation_seed() + static_cast<uint64_t>(c.train().validation_episodes()) >
          sim::kEvalSeedBase) {
    return FieldError("train.validation_seed",
                      "must keep validation seeds off the test seeds [1e9, 2e9)",
                      std::to_string(c.train().validation_seed()));
  }
  if (c.train().warmup_episodes() < 0) {
    return FieldError("train.warmup_episodes", "must be >= 0", Str(c.train().warmup_episodes()));
  }
  if (!(c.sac().gamma() > 0.0 && c.sac().gamma() < 1.0)) {
    return FieldError("sac.gamma", "must be in (0, 1)", Str(c.sac().gamma()));
  }
  if (!(c.sac().initial_alpha() > 0.0)) {
    return FieldError("sac.initial_alpha", "must be > 0", Str(c.sac().initial_alpha()));
  }
  if (!(c.intrinsic().beta_init() > 0.0)) {
    return FieldError("intrinsic.beta_init", "must be > 0", Str(c.intrinsic().beta_init()));
  }
  if (c.networks().log_std_min() != nn::kLogStdMin ||
      c.networks().log_std_max() != nn::kLogStdMax) {
    return FieldError("networks.log_std_min/max", "only [-20, 2] is implemented",
                      Str(c.networks().log_std_min()) + ", " + Str(c.networks().log_std_max()));
  }
  if (!(c.sac().residual_anchor() >= 0.0 && std::isfinite(c.sac().residual_anchor()))) {
    return FieldError("sac.residual_anchor", "must be finite and >= 0",
                      Str(c.sac().residual_anchor()));
  }
  if (c.sac().critic_warmup_episodes() < 0) {
    return FieldError("sac.critic_warmup_episodes", "must be >= 0",
                      Str(c.sac().critic_warmup_episodes()));
  }
  const proto::ImitationConfig& im = c.imitation();
  if (im.demo_episodes() < 0) {
    return FieldError("imitation.demo_episodes", "must be >= 0", Str(im.demo_episodes()));
  }
  if (im.pretrain_updates() < 0) {
    return FieldError("imitation.pretrain_updates", "must be >= 0", Str(im.pretrain_updates()));
  }
  if (!(im.weight() >= 0.0 && std::isfinite(im.weight()))) {
    return FieldError("imitation.weight", "must be finite and >= 0", Str(im.weight()));
  }
  if (im.anneal_episodes() < 0) {
    return FieldError("imitation.anneal_episodes", "must be >= 0", Str(im.anneal_episodes()));
  }
  CEMRRL_RETURN_IF_ERROR(CheckPositive("imitation.batch_size", im.batch_size()));
  if (im.critic_warmup_episodes() < 0) {
    return FieldError("imitation.critic_warmup_episodes", "must be >= 0",
                      Str(im.critic_warmup_episodes()));
  }
  if (im.dagger_rounds() < 0) {
    return FieldError("imitation.dagger_rounds", "must be >= 0", Str(im.dagger_rounds()));
  }
  if (im.dagger_rounds() > 0 && im.dagger_episodes() <= 0) {
    return FieldError("imitation.dagger_episodes", "must be > 0 when dagger_rounds > 0",
                      Str(im.dagger_episodes()));
  }
  if (im.demo_episodes() == 0 && (im.pretrain_updates() > 0 || im.weight() > 0.0 ||
                                  im.critic_warmup_episodes() > 0 ||
                                  im.objective() != proto::ImitationConfig::LIKELIHOOD)) {
    return FieldError("imitation.demo_episodes",
                      "must be > 0 when imitation.pretrain_updates, weight, objective or "
                      "critic_warmup_episodes is set",
                      Str(im.demo_episodes()));
  }
  if (c.algorithm() == RunConfig::MR_ATT_RL) {
    const proto::DqnConfig& q = c.dqn();
    if (im.demo_episodes() > 0) {
      return FieldError("imitation.demo_episodes",
                        "does not apply to MR_ATT_RL (behaviour cloning trains SAC actors)",
                        Str(im.demo_episodes()));
    }
    if (!(q.epsilon_start() >= 0.0 && q.epsilon_start() <= 1.0)) {
      return FieldError("dqn.epsilon_start", "must be in [0, 1]", Str(q.epsilon_start()));
    }
    if (!(q.epsilon_end() >= 0.0 && q.epsilon_end() <= 1.0)) {
      return FieldError("dqn.epsilon_end", "must be in [0, 1]", Str(q.epsilon_end()));
    }
    if (q.epsilon_decay_episodes() < 0) {
      return FieldError("dqn.epsilon_decay_episodes", "must be >= 0",
                        Str(q.epsilon_decay_episodes()));
    }
    CEMRRL_RETURN_IF_ERROR(CheckPositive("dqn.target_update_interval", q.target_update_interval()));
    if (!(q.huber_delta() > 0.0)) {
      return FieldError("dqn.huber_delta", "must be > 0", Str(q.huber_delta()));
    }
    CEMRRL_RETURN_IF_ERROR(CheckPositive("dqn.speeds", q.speeds()));
    CEMRRL_RETURN_IF_ERROR(CheckPositive("dqn.turn_rates", q.turn_rates()));
    CEMRRL_RETURN_IF_ERROR(CheckPositive("dqn.headings", q.headings()));
  }
  if (c.ablation() != RunConfig::NONE && !idl::HasIntrinsic(c.algorithm())) {
    return FieldError("ablation", "applies to CEMRRL / CEMRRL_ATT only",
                      RunConfig::Ablation_Name(c.ablation()) + " with " +
                          RunConfig::Algorithm_Name(c.algorithm()));
  }
  return OkStatus();
}

Result<sim::WorldModel> MakeWorld(const RunConfig& c) {
  Result<sim::WorldModel> world = sim::MakeScenario(c.scenario());
  if (!world.ok()) {
    return InvalidArgument("config field scenario: " + world.status().message());
  }
  const sim::Profile want =
      c.profile() == RunConfig::REFERENCE ? sim::Profile::kReference : sim::Profile::kPaper;
  if (world->profile != want) {
    return FieldError("profile", "must match the scenario's profile (scenario \"" +
                                     c.scenario() + "\")",
                      RunConfig::Profile_Name(c.profile()));
  }
  const int k = c.networks().nearest_pedestrians();
  if (k < 0 || k > sim::kMaxObservedHumans) {
    return FieldError("networks.nearest_pedestrians", "must be in [0, 32]", Str(k));
  }
  world->k_nearest = k;
  if (world->residual_scale == 0.0 && c.sac().residual_anchor() != 0.0) {
    return FieldError("sac.residual_anchor",
                      "applies only with residual control (the scenario's residual_scale > 0)",
                      Str(c.sac().residual_anchor()));
  }
  if (c.sac().residual_anchor_q_filter() && c.sac().residual_anchor() <= 0.0) {
    return FieldError("sac.residual_anchor_q_filter", "filters the anchor: needs sac.residual_anchor > 0",
                      "true");
  }
  if (world->residual_scale > 0.0 && c.imitation().demo_episodes() > 0) {
    // The teacher's actions are absolute; a residual policy's are corrections to it.
    return FieldError("imitation.demo_episodes",
                      "must be 0 with the scenario's residual_scale > 0 (residual actions "
                      "already start from the scripted controller)",
                      Str(c.imitation().demo_episodes()));
  }
  return world;
}

IntrinsicOptions MakeIntrinsic(const RunConfig& c, int joint_dim) {
  const auto& n = c.networks();
  const bool paper_style = n.intrinsic_style() == proto::NetworkConfig::LAYERNORM_LEAKY_RELU;
  IntrinsicOptions o =
      paper_style ? PaperIntrinsicOptions(joint_dim) : ReferenceIntrinsicOptions(joint_dim);
  const std::vector<int> rnd_default = paper_style ? std::vector<int>{128}
                                                   : std::vector<int>{128, 128, 128, 128};
  const std::vector<int> deep_default = paper_style ? std::vector<int>{128, 128, 128}
                                                    : std::vector<int>{128, 128};
  o.rnd.sizes = Sizes(joint_dim, n.rnd_hidden(), rnd_default, n.rnd_out());
  o.embed.sizes = Sizes(joint_dim, n.embedding_hidden(), deep_default, n.embedding_dim());
  o.inverse.sizes = Sizes(2 * n.embedding_dim(), n.inverse_hidden(), deep_default, kJointAction);
  o.orthogonal_init = !paper_style;
  o.rnd_mse_loss = c.intrinsic().novelty_loss() == proto::IntrinsicConfig::MSE;
  o.alpha = c.intrinsic().novelty_alpha();
  o.lambda = c.intrinsic().lambda();
  o.beta_init = c.intrinsic().beta_init();
  o.target_joint_entropy = c.intrinsic().joint_target_entropy();
  o.beta_per_episode = c.intrinsic().beta_per_episode();
  o.terms.novelty = c.ablation() != RunConfig::EB_PE;
  o.terms.bonus = c.ablation() != RunConfig::NF_PE;
  o.terms.entropy = c.ablation() != RunConfig::NF_EB;
  o.seed = StreamSeed(c.seed(), kSeedIntrinsic);
  return o;
}

SacOptions MakeSac(const RunConfig& c, const Dims& dims, double gamma_step) {
  SacOptions o;
  o.dims = dims;
  o.actor_hidden = Hidden(c.networks().actor_hidden());
  o.critic_hidden = Hidden(c.networks().critic_hidden());
  o.critic_style.separate_twins = c.networks().critic_separate_twins();
  o.critic_style.layer_norm = c.networks().critic_layer_norm();
  o.attention = idl::IsAttention(c.algorithm());
  o.attention_shape.in_dim = sim::kRowDim;
  o.attention_shape.model_dim = c.networks().attention_dim();
  o.attention_shape.heads = c.networks().attention_heads();
  o.attention_shape.ffn_dim = c.networks().attention_ffn();
  o.gamma_step = gamma_step;
  o.tau = c.sac().tau();
  o.reward_scale = c.sac().reward_scale();
  o.initial_alpha = c.sac().initial_alpha();
  o.target_entropy = c.sac().target_entropy();
  // CEMRRL puts c_s = -beta log pi into r_int; NF-EB drops c_s, so SAC's alpha returns.
  o.entropy_in_reward = idl::HasIntrinsic(c.algorithm()) && c.ablation() != RunConfig::NF_EB;
  o.intrinsic_coef = c.sac().critic_intrinsic_coef();
  o.followers_bootstrap_at_goal = c.sac().followers_bootstrap_at_goal();
  // The residual anchor is a squared error on tanh(mu) (a likelihood of a = 0 would also
  // shrink sigma, i.e. stop exploring); cloning (refused with it) chooses its own.
  o.clone_objective = c.imitation().objective() == proto::ImitationConfig::SQUARED_ERROR ||
                              c.sac().residual_anchor() > 0.0
                          ? CloneObjective::kSquaredError
                          : CloneObjective::kLikelihood;
  o.seed = StreamSeed(c.seed(), kSeedSac);
  return o;
}

DqnOptions MakeDqn(const RunConfig& c, const Dims& dims, const sim::WorldModel& world,
                   double gamma_step) {
  const proto::DqnConfig& q = c.dqn();
  DqnOptions o;
  o.dims = dims;
  o.hidden = Hidden(c.networks().critic_hidden());  // the Q-network is the value network
  o.attention = true;
  o.attention_shape.in_dim = sim::kRowDim;
  o.attention_shape.model_dim = c.networks().attention_dim();
  o.attention_shape.heads = c.networks().attention_heads();
  o.attention_shape.ffn_dim = c.networks().attention_ffn();
  o.actions = DiscreteActionsFor(world, q.speeds(), q.turn_rates(), q.headings());
  // The actors see only the policy version: epsilon's episodes past the warm-up, in updates.
  o.epsilon.start = q.epsilon_start();
  o.epsilon.end = q.epsilon_end();
  o.epsilon.decay_updates = q.epsilon_decay_episodes() * c.sac().ac_updates_per_episode();
  o.gamma_step = gamma_step;
  o.reward_scale = c.sac().reward_scale();
  o.huber_delta = q.huber_delta();
  o.target_update_interval = q.target_update_interval();
  o.followers_bootstrap_at_goal = c.sac().followers_bootstrap_at_goal();
  o.seed = StreamSeed(c.seed(), kSeedSac);
  return o;
}

nn::PolySchedule Schedule(double a, double b, double p, double base) {
  nn::PolySchedule s;
  s.a = a;
  s.b = b;
  s.p = p;
  s.base = base;
  return s;
}

}  // namespace

uint64_t StreamSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed ^ (0x9e3779b97f4a7c15ULL * (stream + 1));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double StepDiscount(const RunConfig& c, const sim::WorldModel& world) {
  if (c.sac().discount_rule() == proto::SacConfig::PER_STEP) return c.sac().gamma();
  // The paper's gamma^(t * v_pref): one step covers dt seconds at v_pref.
  return std::pow(c.sac().gamma(), world.time_step * world.robot_v_pref);
}

Result<TrainOptions> MakeTrainOptions(const RunConfig& c) {
  CEMRRL_RETURN_IF_ERROR(ValidateRanges(c));
  CEMRRL_ASSIGN_OR_RETURN(sim::WorldModel world, MakeWorld(c));
  TrainOptions o;
  o.world = world;
  o.attention = idl::IsAttention(c.algorithm());
  if (o.attention && c.networks().attention_heads() > 0 &&
      c.networks().attention_dim() % c.networks().attention_heads() != 0) {
    return FieldError("networks.attention_dim", "must be a multiple of attention_heads",
                      Str(c.networks().attention_dim()));
  }
  o.dims.joint_dim = sim::kJointDim;
  o.dims.self_dim = sim::kSelfDim;
  o.dims.row_dim = sim::kRowDim;
  if (o.attention) {
    o.dims.att_rows = 2 + world.num_humans;
    o.dims.obs_dim = sim::kSelfDim + o.dims.att_rows * sim::kRowDim;
  } else {
    o.dims.att_rows = 0;
    o.dims.obs_dim = sim::MlpObsDim(world.k_nearest);
  }
  o.intrinsic_enabled = idl::HasIntrinsic(c.algorithm());
  o.value_based = c.algorithm() == RunConfig::MR_ATT_RL;
  o.sac = MakeSac(c, o.dims, StepDiscount(c, world));
  o.sac.zero_initial_mean = world.residual_scale > 0.0;
  if (o.value_based) {
    o.dqn = MakeDqn(c, o.dims, world, StepDiscount(c, world));
    o.actor = MakeQPolicyConfig(o.dqn);
  } else {
    o.actor = MakeActorConfig(o.sac);
  }
  o.intrinsic = MakeIntrinsic(c, o.dims.joint_dim);
  const auto& st = c.step_size();
  o.slow = Schedule(st.slow_a(), st.slow_b(), st.slow_p(), st.base());
  o.fast = Schedule(st.fast_a(), st.fast_b(), st.fast_p(), st.base());
  o.warmup_episodes = c.train().warmup_episodes();
  o.ac_updates_per_episode = c.sac().ac_updates_per_episode();
  o.ac_batch = c.sac().batch_size();
  o.ac_trajectory_uniform = c.sac().sampling() == proto::SacConfig::TRAJECTORY_UNIFORM;
  o.timeouts_terminal = c.sac().timeouts_terminal();
  o.ac_replay_capacity = c.sac().replay_capacity();
  o.intrinsic_updates_per_step = c.intrinsic().updates_per_step();
  o.intrinsic_steps_per_update = c.intrinsic().steps_per_update();
  o.intrinsic_batch = c.intrinsic().batch_size();
  o.intrinsic_replay_capacity = c.intrinsic().replay_capacity();
  o.seed = c.seed();
  o.demo_episodes = c.imitation().demo_episodes();
  o.clone_pretrain_updates = c.imitation().pretrain_updates();
  o.clone_weight = c.imitation().weight();
  o.clone_anneal_episodes = c.imitation().anneal_episodes();
  o.clone_batch = c.imitation().batch_size();
  o.dagger_rounds = c.imitation().dagger_rounds();
  o.dagger_episodes = c.imitation().dagger_episodes();
  // Either field freezes the actors; imitation's needs demonstrations (checked above).
  o.critic_warmup_episodes = std::max<int64_t>(c.imitation().critic_warmup_episodes(),
                                               c.sac().critic_warmup_episodes());
  o.residual_anchor = c.sac().residual_anchor();
  o.residual_anchor_q_filter = c.sac().residual_anchor_q_filter();
  return o;
}

double CloneWeight(const TrainOptions& o, int64_t episodes) {
  if (o.demo_episodes == 0 || o.clone_weight <= 0.0) return 0.0;
  if (o.clone_anneal_episodes == 0) return o.clone_weight;
  const double left = 1.0 - static_cast<double>(episodes) / o.clone_anneal_episodes;
  return o.clone_weight * std::max(0.0, left);
}

}  // namespace cemrrl::learner
