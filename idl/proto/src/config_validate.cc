// Semantic checks of a parsed RunConfig; the first violated rule is reported as
// "<file:line:col>: field <path>: <rule>, got <value>".
#include <sstream>

#include "config_internal.h"

namespace cemrrl::idl::internal {

namespace {

class Checker {
 public:
  explicit Checker(const Locator& locate) : locate_(locate) {}

  template <typename T>
  void Require(bool ok, std::string_view path, std::string_view rule, const T& value) {
    if (ok || !status_.ok()) return;
    std::ostringstream msg;
    msg << locate_(path) << ": field " << path << ": " << rule << ", got " << value;
    status_ = InvalidArgument(msg.str());
  }
  template <typename T>
  void Positive(T value, std::string_view path) { Require(value > 0, path, "must be > 0", value); }
  template <typename T>
  void NonNegative(T value, std::string_view path) {
    Require(value >= 0, path, "must be >= 0", value);
  }
  void Sizes(const google::protobuf::RepeatedField<int32_t>& sizes, std::string_view path) {
    Require(!sizes.empty(), path, "must list at least one layer size", "[]");
    for (int32_t s : sizes) Require(s > 0, path, "layer sizes must be > 0", s);
  }
  const Status& status() const { return status_; }

 private:
  const Locator& locate_;
  Status status_;
};

bool IsIdentifier(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

void CheckTop(const proto::RunConfig& c, Checker& k) {
  k.Require(IsIdentifier(c.run_id()), "run_id", "must be non-empty [A-Za-z0-9_-]",
            "\"" + c.run_id() + "\"");
  k.Require(!c.scenario().empty(), "scenario", "must be non-empty", "\"\"");
  // A profile named inside the scenario string must agree with the run's profile.
  const bool paper = c.profile() == proto::RunConfig::PAPER;
  const std::string other = paper ? "profile=reference" : "profile=paper";
  k.Require(c.scenario().find(other) == std::string::npos, "scenario",
            std::string("names ") + other + " but profile is " +
                proto::RunConfig::Profile_Name(c.profile()),
            "\"" + c.scenario() + "\"");
  const bool cemrrl = c.algorithm() == proto::RunConfig::CEMRRL ||
                      c.algorithm() == proto::RunConfig::CEMRRL_ATT;
  k.Require(cemrrl || c.ablation() == proto::RunConfig::NONE, "ablation",
            "ablations need algorithm CEMRRL or CEMRRL_ATT",
            proto::RunConfig::Ablation_Name(c.ablation()));
  const proto::TrainConfig& t = c.train();
  k.Positive(t.episodes(), "train.episodes");
  k.NonNegative(t.warmup_episodes(), "train.warmup_episodes");
  k.Require(t.warmup_episodes() < t.episodes(), "train.warmup_episodes",
            "must be < train.episodes", t.warmup_episodes());
  k.NonNegative(t.checkpoint_every_episodes(), "train.checkpoint_every_episodes");
}

void CheckLearners(const proto::RunConfig& c, Checker& k) {
  const proto::SacConfig& s = c.sac();
  k.Positive(s.batch_size(), "sac.batch_size");
  k.Require(s.replay_capacity() >= s.batch_size(), "sac.replay_capacity",
            "must be >= sac.batch_size", s.replay_capacity());
  k.Require(s.gamma() > 0 && s.gamma() < 1, "sac.gamma", "must be in (0, 1)", s.gamma());
  k.Require(s.tau() > 0 && s.tau() <= 1, "sac.tau", "must be in (0, 1]", s.tau());
  k.Positive(s.reward_scale(), "sac.reward_scale");
  k.NonNegative(s.critic_intrinsic_coef(), "sac.critic_intrinsic_coef");
  k.Positive(s.initial_alpha(), "sac.initial_alpha");
  k.Positive(s.ac_updates_per_episode(), "sac.ac_updates_per_episode");
  const proto::IntrinsicConfig& i = c.intrinsic();
  k.Positive(i.beta_init(), "intrinsic.beta_init");
  k.NonNegative(i.novelty_alpha(), "intrinsic.novelty_alpha");
  k.Positive(i.lambda(), "intrinsic.lambda");
  k.NonNegative(i.updates_per_step(), "intrinsic.updates_per_step");
  k.Positive(i.batch_size(), "intrinsic.batch_size");
  k.Require(i.replay_capacity() >= i.batch_size(), "intrinsic.replay_capacity",
            "must be >= intrinsic.batch_size", i.replay_capacity());
  const proto::StepSizeConfig& z = c.step_size();
  k.Positive(z.slow_a(), "step_size.slow_a");
  k.Positive(z.slow_b(), "step_size.slow_b");
  k.Positive(z.slow_p(), "step_size.slow_p");
  k.Positive(z.fast_a(), "step_size.fast_a");
  k.Positive(z.fast_b(), "step_size.fast_b");
  k.Positive(z.fast_p(), "step_size.fast_p");
  k.NonNegative(z.base(), "step_size.base");
}

void CheckNetworks(const proto::NetworkConfig& n, Checker& k) {
  k.Sizes(n.actor_hidden(), "networks.actor_hidden");
  k.Sizes(n.critic_hidden(), "networks.critic_hidden");
  k.Sizes(n.rnd_hidden(), "networks.rnd_hidden");
  k.Sizes(n.embedding_hidden(), "networks.embedding_hidden");
  k.Sizes(n.inverse_hidden(), "networks.inverse_hidden");
  k.Positive(n.rnd_out(), "networks.rnd_out");
  k.Positive(n.embedding_dim(), "networks.embedding_dim");
  k.Require(n.log_std_min() < n.log_std_max(), "networks.log_std_min",
            "must be < networks.log_std_max", n.log_std_min());
  k.Positive(n.attention_heads(), "networks.attention_heads");
  k.Require(n.attention_heads() > 0 && n.attention_dim() % n.attention_heads() == 0,
            "networks.attention_dim", "must be a positive multiple of attention_heads",
            n.attention_dim());
  k.Positive(n.attention_ffn(), "networks.attention_ffn");
  k.NonNegative(n.nearest_pedestrians(), "networks.nearest_pedestrians");
}

void CheckEvalAndDistributed(const proto::RunConfig& c, Checker& k) {
  k.Require(!c.eval().humans().empty(), "eval.humans", "must list at least one count", "[]");
  for (int32_t h : c.eval().humans()) k.NonNegative(h, "eval.humans");
  k.Positive(c.eval().episodes(), "eval.episodes");
  const proto::DistributedConfig& d = c.distributed();
  k.Positive(d.num_actors(), "distributed.num_actors");
  k.Positive(d.envs_per_actor(), "distributed.envs_per_actor");
  k.NonNegative(d.max_policy_lag(), "distributed.max_policy_lag");
  k.Require(!d.lockstep() || (d.num_actors() == 1 && d.envs_per_actor() == 1),
            "distributed.lockstep", "needs num_actors = envs_per_actor = 1", "true");
  // DDS port mapping limits domain ids to 0..232.
  k.Require(d.domain_id() >= 0 && d.domain_id() <= 232, "distributed.domain_id",
            "must be in [0, 232]", d.domain_id());
  k.Positive(d.transition_queue_depth(), "distributed.transition_queue_depth");
  k.Positive(d.trajectory_queue_depth(), "distributed.trajectory_queue_depth");
  k.Positive(d.stats_queue_depth(), "distributed.stats_queue_depth");
}

}  // namespace

Status Validate(const proto::RunConfig& config, const Locator& locate) {
  Checker k(locate);
  CheckTop(config, k);
  CheckLearners(config, k);
  CheckNetworks(config.networks(), k);
  CheckEvalAndDistributed(config, k);
  return k.status();
}

}  // namespace cemrrl::idl::internal
