// Checkpoint capture / restore: a flat list of named parameter blocks (values + optional
// Adam), named RNG snapshots and named counters, so that adding a network to a learner
// only requires it to appear in that learner's VisitState.
#include "cemrrl/learner/checkpointing.h"

#include <chrono>
#include <map>
#include <vector>

#include <spdlog/spdlog.h>

#include "cemrrl/idl/checkpoint.h"

namespace cemrrl::learner {
namespace {

struct Block {
  std::string name;
  nn::Vector<float>* values;
  uint64_t fingerprint;
  nn::Adam<float>* adam;  // null for tracked-only blocks (target critics, frozen RND)
};

std::vector<Block> Blocks(const TrainerViews& v) {
  std::vector<Block> out;
  if (v.ac) {
    v.ac->VisitNetworks([&](const std::string& name, nn::ParamBuffer<float>* p,
                           nn::Adam<float>* adam) {
      out.push_back({name, &p->values(), p->fingerprint(), adam});
    });
  }
  if (IntrinsicReward* r = v.intrinsic ? v.intrinsic->reward() : nullptr) {
    r->VisitState([&](const std::string& name, nn::ParamBuffer<float>* p, nn::Adam<float>* adam) {
      out.push_back({"intrinsic." + name, &p->values(), p->fingerprint(), adam});
    });
    out.push_back({"intrinsic.log_beta", &r->log_beta(), 0, &r->beta_adam()});
  }
  return out;
}

template <typename Repeated>
void Assign(const nn::Vector<float>& v, Repeated* out) {
  out->Assign(v.data(), v.data() + v.size());
}

template <typename Repeated>
void CopyTo(const Repeated& in, nn::Vector<float>* v) {
  for (int i = 0; i < in.size(); ++i) (*v)[i] = in.Get(i);
}

// Checks every block exists with the right sizes and fingerprint before anything is touched.
Status CheckBlocks(const std::vector<Block>& blocks,
                   const std::map<std::string, const proto::NetworkParams*>& nets,
                   const std::map<std::string, const proto::AdamState*>& adams) {
  for (const Block& b : blocks) {
    const auto n = nets.find(b.name);
    if (n == nets.end()) return FailedPrecondition("checkpoint has no network '" + b.name + "'");
    if (n->second->fingerprint() != b.fingerprint ||
        n->second->params_size() != b.values->size()) {
      return FailedPrecondition("network '" + b.name + "': architecture differs (" +
                                std::to_string(n->second->params_size()) + " saved values vs " +
                                std::to_string(b.values->size()) + " in this config)");
    }
    if (!b.adam) continue;
    const auto a = adams.find(b.name);
    if (a == adams.end()) return FailedPrecondition("checkpoint has no optimizer '" + b.name + "'");
    if (a->second->m_size() != b.adam->m().size() || a->second->v_size() != b.adam->v().size()) {
      return FailedPrecondition("optimizer '" + b.name + "': moment sizes differ");
    }
  }
  return OkStatus();
}

// The learners' replays by checkpoint name; the intrinsic one is absent for MR-SAC.
struct ReplayView {
  std::string name;
  replay::TransitionBuffer* buffer;
  std::function<int64_t()> progress;
  std::function<void(int64_t)> set_progress;
};

std::vector<ReplayView> Replays(const TrainerViews& v) {
  std::vector<ReplayView> out;
  ActorCriticLearner* ac = v.ac;
  IntrinsicLearner* in = v.intrinsic;
  if (ac) {
    out.push_back({"ac", &ac->mutable_replay(), [ac] { return ac->warmup_progress(); },
                   [ac](int64_t n) { ac->set_warmup_progress(n); }});
  }
  if (in && in->mutable_replay()) {
    out.push_back({"intrinsic", in->mutable_replay(), [in] { return in->warmup_progress(); },
                   [in](int64_t n) { in->set_warmup_progress(n); }});
  }
  return out;
}

// Matches every replay of the trainer to its snapshot and checks the bytes (nothing
// written). *found stays empty when the checkpoint has no replays at all.
Status CheckReplays(const proto::Checkpoint& ck, const std::vector<ReplayView>& replays,
                    std::vector<const proto::ReplaySnapshot*>* found) {
  if (ck.replays_size() == 0) return OkStatus();
  for (const ReplayView& r : replays) {
    const proto::ReplaySnapshot* snap = nullptr;
    for (const proto::ReplaySnapshot& s : ck.replays()) {
      if (s.name() == r.name) snap = &s;
    }
    if (!snap) return FailedPrecondition("checkpoint has no replay '" + r.name + "'");
    const Status s = r.buffer->CheckSnapshot(snap->data());
    if (!s.ok()) return Status(s.code(), "replay '" + r.name + "': " + s.message());
    found->push_back(snap);
  }
  return OkStatus();
}

}  // namespace

proto::Checkpoint CaptureCheckpoint(const TrainerViews& views, const proto::RunConfig& config) {
  proto::Checkpoint ck;
  ck.set_format_version(idl::kCheckpointFormatVersion);
  ck.set_role(views.role);
  *ck.mutable_config() = config;
  for (const Block& b : Blocks(views)) {
    proto::NetworkParams* n = ck.add_networks();
    n->set_name(b.name);
    n->set_fingerprint(b.fingerprint);
    Assign(*b.values, n->mutable_params());
    if (!b.adam) continue;
    proto::AdamState* a = ck.add_optimizers();
    a->set_name(b.name);
    a->set_step(b.adam->step());
    Assign(b.adam->m(), a->mutable_m());
    Assign(b.adam->v(), a->mutable_v());
  }
  views.visit_rngs([&](const std::string& name, Rng* rng) {
    *ck.add_rngs() = idl::RngStateToProto(name, rng->snapshot());
  });
  views.visit_counters([&](const std::string& name, int64_t* value) {
    proto::Scalar* s = ck.add_scalars();
    s->set_name("counter/" + name);
    s->set_value(static_cast<double>(*value));  // exact below 2^53
  });
  if (config.train().checkpoint_replay()) {
    for (const ReplayView& r : Replays(views)) {
      proto::ReplaySnapshot* snap = ck.add_replays();
      snap->set_name(r.name);
      r.buffer->AppendSnapshot(snap->mutable_data());
      snap->set_warmup_progress(r.progress());
    }
  }
  proto::Counters* c = ck.mutable_counters();
  c->set_episodes(CheckpointCounter(ck, "episodes"));
  c->set_env_steps(CheckpointCounter(ck, "env_steps"));
  c->set_ac_updates(CheckpointCounter(ck, "ac_updates"));
  c->set_intrinsic_updates(CheckpointCounter(ck, "intrinsic_updates"));
  if (views.ac) {
    c->set_policy_version(views.ac->updates());
    for (const auto& [stream, mark] : views.ac->stream_marks()) {
      proto::StreamMark* m = ck.add_ingested_streams();
      m->set_actor(stream.first);
      m->set_env(stream.second);
      m->set_actor_instance(mark.actor_instance);
      m->set_episode(mark.episode);
    }
  }
  ck.set_created_unix_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count());
  return ck;
}

ActorCriticLearner::StreamMarks StreamMarksFromCheckpoint(const proto::Checkpoint& checkpoint) {
  ActorCriticLearner::StreamMarks marks;
  for (const proto::StreamMark& m : checkpoint.ingested_streams()) {
    marks[{m.actor(), m.env()}] = {m.actor_instance(), m.episode()};
  }
  return marks;
}

Status RestoreCheckpoint(const proto::Checkpoint& ck, const TrainerViews& views) {
  std::map<std::string, const proto::NetworkParams*> nets;
  std::map<std::string, const proto::AdamState*> adams;
  std::map<std::string, const proto::RngState*> rngs;
  for (const proto::NetworkParams& n : ck.networks()) nets[n.name()] = &n;
  for (const proto::AdamState& a : ck.optimizers()) adams[a.name()] = &a;
  for (const proto::RngState& r : ck.rngs()) rngs[r.name()] = &r;
  const std::vector<Block> blocks = Blocks(views);
  CEMRRL_RETURN_IF_ERROR(CheckBlocks(blocks, nets, adams));
  // RNGs and counters are checked before anything is written, too.
  Status missing;
  views.visit_rngs([&](const std::string& name, Rng*) {
    const auto r = rngs.find(name);
    if (missing.ok() && (r == rngs.end() || !idl::RngStateFromProto(*r->second).ok())) {
      missing = FailedPrecondition("checkpoint has no valid RNG state '" + name + "'");
    }
  });
  views.visit_counters([&](const std::string& name, int64_t*) {
    if (missing.ok() && CheckpointCounter(ck, name) < 0) {
      missing = FailedPrecondition("checkpoint has no counter '" + name + "'");
    }
  });
  CEMRRL_RETURN_IF_ERROR(missing);
  const std::vector<ReplayView> replays = Replays(views);
  std::vector<const proto::ReplaySnapshot*> snaps;
  CEMRRL_RETURN_IF_ERROR(CheckReplays(ck, replays, &snaps));
  for (const Block& b : blocks) {
    CopyTo(nets.at(b.name)->params(), b.values);
    if (!b.adam) continue;
    const proto::AdamState& a = *adams.at(b.name);
    CopyTo(a.m(), &b.adam->m());
    CopyTo(a.v(), &b.adam->v());
    b.adam->set_step(a.step());
  }
  views.visit_rngs([&](const std::string& name, Rng* rng) {
    rng->restore(idl::RngStateFromProto(*rngs.at(name)).value());
  });
  views.visit_counters(
      [&](const std::string& name, int64_t* value) { *value = CheckpointCounter(ck, name); });
  if (views.ac) views.ac->mutable_stream_marks() = StreamMarksFromCheckpoint(ck);
  if (snaps.empty()) {
    spdlog::warn("checkpoint has no replay contents (written with train.checkpoint_replay="
                 "false): the resumed learners re-warm for train.warmup_episodes episodes "
                 "and do not continue the saved run exactly");
    for (const ReplayView& r : replays) r.set_progress(0);
    return OkStatus();
  }
  for (size_t i = 0; i < replays.size(); ++i) {
    CEMRRL_RETURN_IF_ERROR(replays[i].buffer->RestoreSnapshot(snaps[i]->data()));  // checked
    replays[i].set_progress(snaps[i]->warmup_progress());
  }
  return OkStatus();
}

Result<nn::PolicyWeights> PolicyWeightsFromCheckpoint(const proto::Checkpoint& ck,
                                                      const nn::ActorConfig& config) {
  const nn::Policy probe(config);
  nn::PolicyWeights w;
  w.fingerprint = probe.fingerprint();
  w.version = CheckpointCounter(ck, "ac_updates");
  for (int r = 0; r < kRobots; ++r) {
    const std::string name = "robot" + std::to_string(r) + "." + nn::PolicyPrefix(config);
    const proto::NetworkParams* found = nullptr;
    for (const proto::NetworkParams& n : ck.networks()) {
      if (n.name() == name) found = &n;
    }
    if (!found) return FailedPrecondition("checkpoint has no network '" + name + "'");
    if (found->fingerprint() != w.fingerprint ||
        found->params_size() != static_cast<int>(probe.values().size())) {
      return FailedPrecondition("network '" + name +
                                "': architecture differs from the checkpoint's config");
    }
    w.robots[r].assign(found->params().begin(), found->params().end());
  }
  return w;
}

int64_t CheckpointCounter(const proto::Checkpoint& ck, const std::string& name) {
  const std::string key = "counter/" + name;
  for (const proto::Scalar& s : ck.scalars()) {
    if (s.name() == key) return static_cast<int64_t>(s.value());
  }
  return -1;
}

}  // namespace cemrrl::learner
