// The learner processes' checkpoints: one role's part (or both) through the same
// CaptureCheckpoint / RestoreCheckpoint as the in-process trainer, numbered files with a
// hard-linked <prefix>-latest.ckpt, and the periodic schedule shared by two role threads.
#include "cemrrl/learner/learner_checkpoint.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>
#include <utility>
#include <vector>

#include "cemrrl/base/check.h"
#include "cemrrl/idl/checkpoint.h"

namespace cemrrl::learner {
namespace fs = std::filesystem;
namespace {

template <typename Repeated>
void AddMissing(const Repeated& from, Repeated* to) {
  std::set<std::string> have;
  for (const auto& x : *to) have.insert(x.name());
  for (const auto& x : from) {
    if (have.count(x.name()) == 0) *to->Add() = x;
  }
}

// "<prefix>-<digits>.ckpt" -> digits, else -1.
int64_t NumberOf(const std::string& name, const std::string& prefix) {
  const std::string head = prefix + "-", tail = ".ckpt";
  if (name.size() <= head.size() + tail.size() || name.rfind(head, 0) != 0) return -1;
  if (name.compare(name.size() - tail.size(), tail.size(), tail) != 0) return -1;
  const std::string digits = name.substr(head.size(), name.size() - head.size() - tail.size());
  for (char c : digits) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
  }
  return std::stoll(digits);
}

void Prune(const std::string& dir, const std::string& prefix, int keep) {
  std::vector<std::pair<int64_t, fs::path>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const int64_t n = NumberOf(e.path().filename().string(), prefix);
    if (n >= 0) found.emplace_back(n, e.path());
  }
  std::sort(found.begin(), found.end());
  for (size_t i = 0; i + keep < found.size(); ++i) fs::remove(found[i].second, ec);
}

}  // namespace

TrainerViews LearnerViews(ActorCriticLearner* ac, IntrinsicLearner* in) {
  TrainerViews v;
  v.ac = ac;
  v.intrinsic = in;
  v.role = ac && in ? "both" : ac ? "actor_critic" : "intrinsic";
  v.visit_rngs = [ac, in](const RngVisitor& visit) {
    if (ac) {
      if (Rng* updates = ac->update_rng()) visit("sac", updates);
      visit("ac_replay", &ac->rng());
      if (Rng* demo = ac->demo_rng()) visit("demo", demo);
    }
    if (in) visit("intrinsic_replay", &in->rng());
  };
  v.visit_counters = [ac, in](const CounterVisitor& visit) {
    // Derived (restored through ac_episodes / intrinsic_episodes); the launcher reads it.
    int64_t episodes = ac ? ac->counters().episodes : in->counters().episodes;
    visit("episodes", &episodes);
    if (ac) {
      int64_t updates = ac->updates();  // the policy version and e of the schedules
      visit("ac_updates", &updates);
      ac->set_updates(updates);
      visit("ac_episodes", &ac->mutable_counters().episodes);
      visit("ac_transitions", &ac->mutable_counters().transitions);
    }
    if (in) {
      visit("intrinsic_steps", &in->mutable_counters().steps);
      visit("intrinsic_updates", &in->mutable_counters().updates);
      visit("intrinsic_episodes", &in->mutable_counters().episodes);
    }
  };
  return v;
}

bool HasIntrinsicPart(const proto::Checkpoint& ck) {
  return ck.role() == "inproc" || ck.role() == "both" || ck.role() == "intrinsic";
}

bool HasActorCriticPart(const proto::Checkpoint& ck) {
  return ck.role() == "inproc" || ck.role() == "both" || ck.role() == "actor_critic";
}

proto::Checkpoint CaptureLearnerCheckpoint(ActorCriticLearner* ac, IntrinsicLearner* in,
                                           const proto::RunConfig& config) {
  CEMRRL_CHECK(ac != nullptr || in != nullptr);
  return CaptureCheckpoint(LearnerViews(ac, in), config);
}

Status RestoreLearnerCheckpoint(const proto::Checkpoint& ck, ActorCriticLearner* ac,
                                IntrinsicLearner* in) {
  CEMRRL_CHECK(ac != nullptr || in != nullptr);
  const std::string role = ck.role().empty() ? "(none)" : ck.role();
  if (in && !HasIntrinsicPart(ck)) {
    return FailedPrecondition("checkpoint of role '" + role +
                              "' has no intrinsic-learner part (needs one written by "
                              "--role intrinsic or both, or train --inproc)");
  }
  if (ac && !HasActorCriticPart(ck)) {
    return FailedPrecondition("checkpoint of role '" + role +
                              "' has no actor-critic part (needs one written by --role "
                              "actor-critic or both, or train --inproc)");
  }
  return RestoreCheckpoint(ck, LearnerViews(ac, in));
}

void MergeCheckpointPart(const proto::Checkpoint& part, proto::Checkpoint* into) {
  const bool intrinsic = HasIntrinsicPart(*into) || HasIntrinsicPart(part);
  const bool ac = HasActorCriticPart(*into) || HasActorCriticPart(part);
  AddMissing(part.networks(), into->mutable_networks());
  AddMissing(part.optimizers(), into->mutable_optimizers());
  AddMissing(part.scalars(), into->mutable_scalars());
  AddMissing(part.rngs(), into->mutable_rngs());
  AddMissing(part.tensors(), into->mutable_tensors());
  AddMissing(part.replays(), into->mutable_replays());
  if (into->ingested_streams().empty()) *into->mutable_ingested_streams() = part.ingested_streams();
  if (intrinsic && ac) into->set_role("both");
  proto::Counters* c = into->mutable_counters();
  c->set_episodes(CheckpointCounter(*into, "episodes"));
  c->set_intrinsic_updates(CheckpointCounter(*into, "intrinsic_updates"));
  c->set_ac_updates(CheckpointCounter(*into, "ac_updates"));
  if (c->ac_updates() >= 0) c->set_policy_version(c->ac_updates());
}

std::string CheckpointPrefix(bool intrinsic, bool actor_critic) {
  if (intrinsic && actor_critic) return "learner";
  return intrinsic ? "learner-intrinsic" : "learner-ac";
}

Status WriteLearnerCheckpoint(const std::string& dir, const std::string& prefix,
                              int64_t episodes, const proto::Checkpoint& ck, int keep) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Internal("cannot create checkpoint folder '" + dir + "': " + ec.message());
  const std::string numbered = dir + "/" + prefix + "-" + std::to_string(episodes) + ".ckpt";
  CEMRRL_RETURN_IF_ERROR(idl::WriteCheckpointAtomic(numbered, ck));
  // Same scheme as train --inproc: latest is the numbered file (one serialization).
  const std::string latest = dir + "/" + prefix + "-latest.ckpt", tmp = latest + ".tmp";
  fs::remove(tmp, ec);
  fs::create_hard_link(numbered, tmp, ec);
  if (!ec) fs::rename(tmp, latest, ec);
  if (ec) CEMRRL_RETURN_IF_ERROR(idl::WriteCheckpointAtomic(latest, ck));
  if (keep > 0) Prune(dir, prefix, keep);
  return OkStatus();
}

Result<std::string> FindLearnerCheckpoint(const std::string& path, bool intrinsic,
                                          bool actor_critic) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return path;
  if (!fs::is_directory(path, ec)) return NotFound("'" + path + "': no such file or folder");
  fs::path dir = path;
  if (fs::is_directory(dir / "checkpoints", ec)) dir /= "checkpoints";
  struct Candidate { const char* name; bool intrinsic, ac; };
  static constexpr Candidate kNames[] = {{"learner-latest.ckpt", true, true},
                                         {"latest.ckpt", true, true},
                                         {"learner-intrinsic-latest.ckpt", true, false},
                                         {"learner-ac-latest.ckpt", false, true}};
  std::string best;
  fs::file_time_type best_time{};
  for (const Candidate& c : kNames) {
    if ((intrinsic && !c.intrinsic) || (actor_critic && !c.ac)) continue;
    const fs::path p = dir / c.name;
    const fs::file_time_type t = fs::last_write_time(p, ec);
    if (ec) continue;
    if (best.empty() || t > best_time) {
      best = p.string();
      best_time = t;
    }
  }
  if (best.empty()) {
    return NotFound("no checkpoint with the " +
                    std::string(intrinsic && actor_critic ? "intrinsic and actor-critic parts"
                                : intrinsic               ? "intrinsic part"
                                                          : "actor-critic part") +
                    " in '" + dir.string() + "'");
  }
  return best;
}

PeriodicCheckpointer::PeriodicCheckpointer(proto::RunConfig config, std::string dir,
                                           int64_t every, bool intrinsic, bool actor_critic,
                                           int keep)
    : config_(std::move(config)),
      dir_(std::move(dir)),
      prefix_(CheckpointPrefix(intrinsic, actor_critic)),
      every_(every),
      intrinsic_(intrinsic),
      actor_critic_(actor_critic),
      keep_(keep) {}

bool PeriodicCheckpointer::Due(int64_t episodes) {
  if (every_ <= 0) return false;
  const int64_t next = (episodes / every_ + 1) * every_;
  if (next_at_ < 0) next_at_ = next;  // the first multiple after a (restored) start
  if (episodes < next_at_) return false;
  next_at_ = next;
  return true;
}

void PeriodicCheckpointer::Write(const proto::Checkpoint& ck, int64_t episodes) {
  const Status st = WriteLearnerCheckpoint(dir_, prefix_, episodes, ck, keep_);
  std::optional<ActorCriticLearner::StreamMarks> marks;
  if (st.ok() && actor_critic_) marks = StreamMarksFromCheckpoint(ck);
  std::lock_guard<std::mutex> lock(results_mu_);
  if (!st.ok()) {
    spdlog::error("periodic checkpoint not written: {}", st.message());
    if (status_.ok()) status_ = DataLoss("periodic checkpoint not written: " + st.message());
    failed_.store(true);
    return;
  }
  ++written_;
  if (marks) written_marks_ = std::move(marks);
  spdlog::info("checkpoint {}/{}-{}.ckpt ({} episodes, policy version {})", dir_, prefix_,
               episodes, episodes, CheckpointCounter(ck, "ac_updates"));
}

Status PeriodicCheckpointer::status() const {
  if (!failed_.load()) return OkStatus();
  std::lock_guard<std::mutex> lock(results_mu_);
  return status_;
}

void PeriodicCheckpointer::OnActorCritic(ActorCriticLearner* ac) {
  // Never waits for the intrinsic thread (it may be writing the merged file).
  std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
  if (!lock.owns_lock() || pending_ || !Due(ac->counters().episodes)) return;
  if (!ac->health().ok()) return;  // never replace a good checkpoint with a diverged one
  proto::Checkpoint ck = CaptureLearnerCheckpoint(ac, nullptr, config_);
  if (!intrinsic_) return Write(ck, ac->counters().episodes);
  pending_ck_ = std::move(ck);
  pending_episodes_ = ac->counters().episodes;
  pending_ = true;
}

void PeriodicCheckpointer::OnIntrinsic(IntrinsicLearner* in) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!actor_critic_) {
    if (Due(in->counters().episodes)) {
      Write(CaptureLearnerCheckpoint(nullptr, in, config_), in->counters().episodes);
    }
    return;
  }
  if (!pending_) return;
  MergeCheckpointPart(CaptureLearnerCheckpoint(nullptr, in, config_), &pending_ck_);
  Write(pending_ck_, pending_episodes_);
  pending_ck_.Clear();
  pending_ = false;
}

int64_t PeriodicCheckpointer::written() const {
  std::lock_guard<std::mutex> lock(results_mu_);
  return written_;
}

std::optional<ActorCriticLearner::StreamMarks> PeriodicCheckpointer::written_marks() const {
  std::lock_guard<std::mutex> lock(results_mu_);
  return written_marks_;
}

}  // namespace cemrrl::learner
