// Semantic checks of a parsed RunConfig; the first violated rule is reported as
// "<file:line:col>: field <path>: <rule>, got <value>".
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>

#include "cemrrl/idl/config.h"
#include "config_internal.h"

namespace cemrrl::idl::internal {

namespace {

namespace pb = google::protobuf;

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

// Every float and double field, present and future, by reflection: text format and --set
// accept inf and nan, and one of them in a step size or a coefficient trains on NaN.
void CheckFinite(const pb::Message& m, const std::string& prefix, Checker& k) {
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const std::string path = prefix.empty() ? f->name() : prefix + "." + f->name();
    const auto cpp = f->cpp_type();
    if (cpp == pb::FieldDescriptor::CPPTYPE_DOUBLE || cpp == pb::FieldDescriptor::CPPTYPE_FLOAT) {
      const bool dbl = cpp == pb::FieldDescriptor::CPPTYPE_DOUBLE;
      if (!f->is_repeated()) {
        const double v = dbl ? r->GetDouble(m, f) : r->GetFloat(m, f);
        k.Require(std::isfinite(v), path, "must be finite", v);
        continue;
      }
      for (int j = 0; j < r->FieldSize(m, f); ++j) {
        const double v = dbl ? r->GetRepeatedDouble(m, f, j) : r->GetRepeatedFloat(m, f, j);
        k.Require(std::isfinite(v), path, "entry " + std::to_string(j) + " must be finite", v);
      }
    } else if (cpp == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (!f->is_repeated()) {
        if (r->HasField(m, f)) CheckFinite(r->GetMessage(m, f), path, k);  // unset: defaults
        continue;
      }
      for (int j = 0; j < r->FieldSize(m, f); ++j) {
        CheckFinite(r->GetRepeatedMessage(m, f, j), path + "[" + std::to_string(j) + "]", k);
      }
    }
  }
}

// Floats of one replay record and bytes of one replay slot. This layer cannot include
// learner::RecordLayout (learner/src/batch.cc) nor sim/observation.h, so it mirrors them:
// obs and next_obs of 3 robots, joint and next_joint, 6 action + 3 log-prob + 3 reward
// floats, r_int, terminated, success, truncated; plus the TransitionBuffer's index of 12
// bytes a slot (episode id, step). A robot's obs is self (9) + rows of 10 for the 2 other
// robots and the pedestrians seen: networks.nearest_pedestrians of them for MLP policies,
// all the scenario's for attention (its humans=N; 32, the most any view holds, when the
// string does not say). tests/idl/config_replay_memory_test.cc holds this to RecordLayout.
struct ReplayRecord {
  int64_t floats = 0;
  int64_t bytes = 0;
};

constexpr int kMaxObservedHumans = 32;

int ScenarioHumans(const std::string& scenario) {
  static const std::regex kHumans(R"([(,]\s*humans\s*=\s*([0-9]{1,3})\s*[,)])");
  std::smatch m;
  if (!std::regex_search(scenario, m, kHumans)) return kMaxObservedHumans;
  return std::min(std::stoi(m[1].str()), kMaxObservedHumans);
}


ReplayRecord EstimateRecord(const proto::RunConfig& c) {
  constexpr int kSelf = 9, kRow = 10, kRobots = 3;
  const int seen = IsAttention(c.algorithm())
                       ? ScenarioHumans(c.scenario())
                       : std::clamp(c.networks().nearest_pedestrians(), 0, kMaxObservedHumans);
  const int64_t obs = kSelf + (2 + seen) * kRow;
  const int64_t joint = kRobots * (kSelf + kRow);
  ReplayRecord r;
  r.floats = 2 * kRobots * obs + 2 * joint + 2 * kRobots + kRobots + kRobots + 4;
  r.bytes = r.floats * static_cast<int64_t>(sizeof(float)) + 12;
  return r;
}

// MemAvailable of /proc/meminfo in bytes; -1 when it cannot be read (no check then).
double MemAvailableBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  double kb = 0;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kb * 1024.0;
  }
  return -1.0;
}

std::string Gb(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g GB", bytes / 1e9);
  return buf;
}

// Both replays are allocated (and zero-filled) whole when a learner starts: a capacity the
// host cannot hold is std::bad_alloc or the OOM killer, so refuse it here. Checkpoints with
// train.checkpoint_replay copy the occupied part once more while they are written; that
// transient is not counted: what is refused here could not even start.
void CheckReplayMemory(const proto::RunConfig& c, Checker& k) {
  if (!k.status().ok()) return;
  const double avail = MemAvailableBytes();
  if (avail < 0) return;
  const ReplayRecord rec = EstimateRecord(c);
  const double sac = static_cast<double>(std::max<int64_t>(0, c.sac().replay_capacity()));
  const double intr = HasIntrinsic(c.algorithm())
                          ? static_cast<double>(std::max<int64_t>(0, c.intrinsic().replay_capacity()))
                          : 0.0;
  const double need = (sac + intr) * static_cast<double>(rec.bytes);
  if (need <= avail) return;
  const bool sac_larger = sac >= intr;
  const char* field = sac_larger ? "sac.replay_capacity" : "intrinsic.replay_capacity";
  const char* other = sac_larger ? "intrinsic.replay_capacity" : "sac.replay_capacity";
  const double other_n = sac_larger ? intr : sac;
  std::string rule = "the replay memory estimate " + Gb(need) + " (" +
                     std::to_string(rec.bytes) + " bytes a transition: " +
                     std::to_string(rec.floats) + " floats + 12 bytes of index";
  if (other_n > 0) {
    rule += "; " + std::string(other) + " adds " + Gb(other_n * static_cast<double>(rec.bytes));
  }
  rule += ") exceeds the " + Gb(avail) + " MemAvailable in /proc/meminfo";
  k.Require(false, field, rule,
            sac_larger ? c.sac().replay_capacity() : c.intrinsic().replay_capacity());
}

void CheckRunId(const proto::RunConfig& c, Checker& k) {
  k.Require(IsIdentifier(c.run_id()), "run_id", "must be non-empty [A-Za-z0-9_-]",
            "\"" + c.run_id() + "\"");
}

void CheckTop(const proto::RunConfig& c, Checker& k) {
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
  k.NonNegative(t.validation_episodes(), "train.validation_episodes");
}

// MR_ATT_RL's own fields.
void CheckDqn(const proto::RunConfig& c, Checker& k) {
  if (c.algorithm() != proto::RunConfig::MR_ATT_RL) return;
  k.Require(c.imitation().demo_episodes() == 0, "imitation.demo_episodes",
            "does not apply to MR_ATT_RL (behaviour cloning trains SAC actors)",
            c.imitation().demo_episodes());
  const proto::DqnConfig& q = c.dqn();
  k.Require(q.epsilon_start() >= 0 && q.epsilon_start() <= 1, "dqn.epsilon_start",
            "must be in [0, 1]", q.epsilon_start());
  k.Require(q.epsilon_end() >= 0 && q.epsilon_end() <= 1, "dqn.epsilon_end",
            "must be in [0, 1]", q.epsilon_end());
  k.NonNegative(q.epsilon_decay_episodes(), "dqn.epsilon_decay_episodes");
  k.Positive(q.target_update_interval(), "dqn.target_update_interval");
  k.Positive(q.huber_delta(), "dqn.huber_delta");
  k.Positive(q.speeds(), "dqn.speeds");
  k.Positive(q.turn_rates(), "dqn.turn_rates");
  k.Positive(q.headings(), "dqn.headings");
}

// Behaviour cloning and the residual's anchor (ours, off in the paper profile).
void CheckImitation(const proto::RunConfig& c, Checker& k) {
  const proto::SacConfig& s = c.sac();
  k.NonNegative(s.residual_anchor(), "sac.residual_anchor");
  k.NonNegative(s.critic_warmup_episodes(), "sac.critic_warmup_episodes");
  const proto::ImitationConfig& im = c.imitation();
  k.NonNegative(im.demo_episodes(), "imitation.demo_episodes");
  k.NonNegative(im.pretrain_updates(), "imitation.pretrain_updates");
  k.NonNegative(im.weight(), "imitation.weight");
  k.NonNegative(im.anneal_episodes(), "imitation.anneal_episodes");
  k.Positive(im.batch_size(), "imitation.batch_size");
  k.NonNegative(im.critic_warmup_episodes(), "imitation.critic_warmup_episodes");
  k.NonNegative(im.dagger_rounds(), "imitation.dagger_rounds");
  k.Require(im.dagger_rounds() == 0 || im.dagger_episodes() > 0, "imitation.dagger_episodes",
            "must be > 0 when dagger_rounds > 0", im.dagger_episodes());
  const bool cloning_set = im.pretrain_updates() > 0 || im.weight() > 0.0 ||
                           im.critic_warmup_episodes() > 0 ||
                           im.objective() != proto::ImitationConfig::LIKELIHOOD ||
                           im.teacher() != proto::ImitationConfig::FORMATION_CONTROLLER;
  const bool planner = im.teacher() != proto::ImitationConfig::FORMATION_CONTROLLER;
  k.Require(planner || (im.planner_clearance() == 0.1 &&
                        im.planner_label() == proto::ImitationConfig::BEST_SEQUENCE),
            "imitation.teacher",
            "must be ORACLE or PERCEIVED_PLANNER when planner_clearance or planner_label is set",
            proto::ImitationConfig::Teacher_Name(im.teacher()));
  k.NonNegative(im.planner_clearance(), "imitation.planner_clearance");
  k.Require(im.demo_episodes() > 0 || !cloning_set, "imitation.demo_episodes",
            "must be > 0 when imitation.pretrain_updates, weight, objective, teacher or "
            "critic_warmup_episodes is set",
            im.demo_episodes());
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
  k.Positive(i.steps_per_update(), "intrinsic.steps_per_update");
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

// The first singular field of `m` whose value differs from `reference`'s (both of the same
// type), with that value as text; an empty name when they agree.
std::pair<std::string, std::string> FirstDifference(const pb::Message& m,
                                                    const pb::Message& reference) {
  const pb::Descriptor* d = m.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    if (f->is_repeated() || f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    std::string got, want;
    pb::TextFormat::PrintFieldValueToString(m, f, -1, &got);
    pb::TextFormat::PrintFieldValueToString(reference, f, -1, &want);
    if (got != want) return {f->name(), got};
  }
  return {};
}

// A field only one method reads must stay at its default under the others: a value set on
// purpose would silently do nothing. "Default" is what the profile alone gives, so a
// resolved config (`cemrrl config --resolved`, every field written out) still loads.
void CheckMethodFields(const proto::RunConfig& c, Checker& k) {
  const std::string algo = proto::RunConfig::Algorithm_Name(c.algorithm());
  if (c.algorithm() != proto::RunConfig::MR_ATT_RL) {
    const auto [field, value] = FirstDifference(c.dqn(), proto::DqnConfig::default_instance());
    k.Require(field.empty(), "dqn." + field,
              "applies to algorithm MR_ATT_RL only (this config's algorithm is " + algo + ")",
              value);
    return;
  }
  proto::RunConfig preset;
  preset.set_profile(c.profile());
  ApplyProfileDefaults(&preset);
  struct NotForDqn {
    const char* path;
    std::string got, want;
    const char* why;
  };
  const auto num = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  const auto flag = [](bool v) { return std::string(v ? "true" : "false"); };
  const NotForDqn fields[] = {
      {"sac.tau", num(c.sac().tau()), num(preset.sac().tau()),
       "MR_ATT_RL copies its target networks every dqn.target_update_interval updates"},
      {"sac.initial_alpha", num(c.sac().initial_alpha()), num(preset.sac().initial_alpha()),
       "MR_ATT_RL has no temperature: it explores epsilon-greedily (dqn.epsilon_*)"},
      {"sac.target_entropy", num(c.sac().target_entropy()), num(preset.sac().target_entropy()),
       "MR_ATT_RL has no temperature: it explores epsilon-greedily (dqn.epsilon_*)"},
      {"networks.critic_separate_twins", flag(c.networks().critic_separate_twins()),
       flag(preset.networks().critic_separate_twins()),
       "MR_ATT_RL's Q-network is one network per robot"},
      {"networks.critic_layer_norm", flag(c.networks().critic_layer_norm()),
       flag(preset.networks().critic_layer_norm()),
       "MR_ATT_RL's Q-network has no LayerNorm"},
      {"sac.critic_warmup_episodes", num(c.sac().critic_warmup_episodes()),
       num(preset.sac().critic_warmup_episodes()),
       "MR_ATT_RL has no actor to hold back"},
      {"sac.residual_anchor", num(c.sac().residual_anchor()), num(preset.sac().residual_anchor()),
       "MR_ATT_RL has no actor to anchor"},
      {"imitation.demo_episodes", num(c.imitation().demo_episodes()),
       num(preset.imitation().demo_episodes()),
       "behaviour cloning trains SAC actors and MR_ATT_RL has none"},
  };
  for (const NotForDqn& f : fields) {
    k.Require(f.got == f.want, f.path,
              std::string("does not apply to MR_ATT_RL (") + f.why + "); leave it at " + f.want,
              f.got);
  }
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
  k.NonNegative(d.resend_window_episodes(), "distributed.resend_window_episodes");
  // Only that the folder exists: its files are checked, naming each one, when a
  // participant loads them (idl/security.h CheckSecurity).
  const std::string& sec = d.security().dir();
  std::error_code ec;
  k.Require(sec.empty() || std::filesystem::is_directory(sec, ec), "distributed.security.dir",
            "must be an existing folder (make one with `cemrrl security init --dir DIR`)",
            "'" + sec + "'");
}

}  // namespace

namespace {

void CheckLearning(const proto::RunConfig& config, Checker& k) {
  CheckFinite(config, "", k);  // first: a NaN would read as a misleading range error below
  CheckTop(config, k);
  CheckLearners(config, k);
  CheckImitation(config, k);
  CheckNetworks(config.networks(), k);
  CheckDqn(config, k);
}

}  // namespace

Status Validate(const proto::RunConfig& config, const Locator& locate) {
  Checker k(locate);
  CheckLearning(config, k);
  CheckMethodFields(config, k);
  CheckRunId(config, k);
  CheckEvalAndDistributed(config, k);
  CheckReplayMemory(config, k);  // last: only for a config that is otherwise sound
  return k.status();
}

Status ValidateLearning(const proto::RunConfig& config, const Locator& locate) {
  Checker k(locate);
  CheckLearning(config, k);
  return k.status();
}

}  // namespace cemrrl::idl::internal

namespace cemrrl::idl {

bool IsAttention(proto::RunConfig::Algorithm a) {
  return a == proto::RunConfig::CEMRRL_ATT || a == proto::RunConfig::MR_SAC_ATT ||
         a == proto::RunConfig::MR_ATT_RL;
}

bool HasIntrinsic(proto::RunConfig::Algorithm a) {
  return a == proto::RunConfig::CEMRRL || a == proto::RunConfig::CEMRRL_ATT;
}

}  // namespace cemrrl::idl
