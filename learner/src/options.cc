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

// What idl::ValidateLearningConfig cannot know: the simulator's test seeds and what nn/
// implements.
Status ValidateForLearner(const RunConfig& c) {
  CEMRRL_RETURN_IF_ERROR(idl::ValidateLearningConfig(c, "config"));
  if (c.train().validation_episodes() > 0 &&
      c.train().validation_seed() < sim::kEvalSeedBase + sim::kEvalSeedsPerScenario * 1000 &&
      c.train().validation_seed() + static_cast<uint64_t>(c.train().validation_episodes()) >
          sim::kEvalSeedBase) {
    return FieldError("train.validation_seed",
                      "must keep validation seeds off the test seeds [1e9, 2e9)",
                      std::to_string(c.train().validation_seed()));
  }
  if (c.networks().log_std_min() != nn::kLogStdMin ||
      c.networks().log_std_max() != nn::kLogStdMax) {
    return FieldError("networks.log_std_min/max", "only [-20, 2] is implemented",
                      Str(c.networks().log_std_min()) + ", " + Str(c.networks().log_std_max()));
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
  if (world->humans_max > 0 && idl::IsAttention(c.algorithm())) {
    // Its observation has one row per pedestrian, so its width would change between episodes.
    return FieldError("scenario",
                      "humans_max needs an MLP method (an attention policy's observation has one "
                      "row per pedestrian)",
                      c.scenario());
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
  o.seed = DeriveSeed(c.seed(), kSeedIntrinsic);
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
  o.seed = DeriveSeed(c.seed(), kSeedSac);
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
  o.seed = DeriveSeed(c.seed(), kSeedSac);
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

double StepDiscount(const RunConfig& c, const sim::WorldModel& world) {
  if (c.sac().discount_rule() == proto::SacConfig::PER_STEP) return c.sac().gamma();
  // The paper's gamma^(t * v_pref): one step covers dt seconds at v_pref.
  return std::pow(c.sac().gamma(), world.time_step * world.robot_v_pref);
}

Result<TrainOptions> MakeTrainOptions(const RunConfig& c) {
  CEMRRL_RETURN_IF_ERROR(ValidateForLearner(c));
  CEMRRL_ASSIGN_OR_RETURN(sim::WorldModel world, MakeWorld(c));
  TrainOptions o;
  o.world = world;
  o.attention = idl::IsAttention(c.algorithm());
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
  switch (c.imitation().teacher()) {
    case proto::ImitationConfig::ORACLE: o.teacher.kind = Teacher::Kind::kOracle; break;
    case proto::ImitationConfig::PERCEIVED_PLANNER:
      o.teacher.kind = Teacher::Kind::kPerceivedPlanner;
      break;
    default: o.teacher.kind = Teacher::Kind::kFormationController; break;
  }
  o.teacher.planner_clearance = c.imitation().planner_clearance();
  o.teacher.planner_elite_mean =
      c.imitation().planner_label() == proto::ImitationConfig::ELITE_MEAN;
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
