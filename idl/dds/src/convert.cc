// messages.h <-> idlc C types (cemrrl_topics.h). Writes borrow the message's buffers
// (_release = false, nothing to free), except a Step's floats, packed into one buffer;
// takes deserialise into the reader's cached C samples and copy out.
#include "convert.h"

#include <algorithm>
#include <array>
#include <string>

#include "cemrrl/base/check.h"
#include "cemrrl_topics.h"

namespace cemrrl::idl::detail {

constexpr size_t kTakeChunk = 64;

void TakeCache::Grow(size_t n) {
  while (samples.size() < n) samples.push_back(dds_alloc(desc->m_size));  // zeroed
  if (infos.size() < n) infos.resize(n);
}

TakeCache::~TakeCache() {
  for (void* s : samples) dds_sample_free(s, desc, DDS_FREE_ALL);
}

namespace {

// ---- C++ -> C (borrowing views) ----

cemrrl_dds_U64Seq View(const std::vector<uint64_t>& v) {
  CEMRRL_CHECK(v.size() <= UINT32_MAX);
  const auto n = static_cast<uint32_t>(v.size());
  return cemrrl_dds_U64Seq{n, n, const_cast<uint64_t*>(v.data()), false};
}

cemrrl_dds_FloatSeq View(const std::vector<float>& v) {
  CEMRRL_CHECK(v.size() <= UINT32_MAX);
  const auto n = static_cast<uint32_t>(v.size());
  return cemrrl_dds_FloatSeq{n, n, const_cast<float*>(v.data()), false};
}

char* View(const std::string& s) { return const_cast<char*>(s.c_str()); }

// Step.data packs the float fields in this order (cemrrl_topics.idl).
constexpr size_t kFields = 7;
static_assert(sizeof(cemrrl_dds_Step{}.lengths) / sizeof(uint32_t) == kFields);

std::array<const std::vector<float>*, kFields> Fields(const StepMsg& m) {
  return {&m.obs, &m.joint_obs, &m.next_joint_obs, &m.action,
          &m.log_prob, &m.reward_ext, &m.next_obs};
}

std::array<std::vector<float>*, kFields> Fields(StepMsg* m) {
  return {&m->obs, &m->joint_obs, &m->next_joint_obs, &m->action,
          &m->log_prob, &m->reward_ext, &m->next_obs};
}

size_t PackedSize(const StepMsg& m) {
  size_t n = 0;
  for (const std::vector<float>* f : Fields(m)) n += f->size();
  return n;
}

// Appends m's floats to *packed, whose capacity the caller reserved (the C step points
// into it, so it must not reallocate).
cemrrl_dds_Step ToC(const StepMsg& m, std::vector<float>* packed) {
  const size_t begin = packed->size();
  CEMRRL_CHECK(packed->capacity() >= begin + PackedSize(m));
  CEMRRL_CHECK(PackedSize(m) <= UINT32_MAX);
  cemrrl_dds_Step c{};
  c.t = m.t;
  c.policy_version = m.policy_version;
  c.terminated = m.terminated;
  c.truncated = m.truncated;
  c.outcome = static_cast<uint8_t>(m.outcome);
  const std::array<const std::vector<float>*, kFields> fields = Fields(m);
  for (size_t k = 0; k < kFields; ++k) {
    c.lengths[k] = static_cast<uint32_t>(fields[k]->size());
    packed->insert(packed->end(), fields[k]->begin(), fields[k]->end());
  }
  const auto n = static_cast<uint32_t>(packed->size() - begin);
  c.data = cemrrl_dds_FloatSeq{n, n, packed->data() + begin, false};
  return c;
}

// ---- C -> C++ (copies) ----

void Assign(const cemrrl_dds_FloatSeq& s, std::vector<float>* v) {
  if (s._length == 0 || s._buffer == nullptr) {
    v->clear();
    return;
  }
  v->assign(s._buffer, s._buffer + s._length);
}

void Assign(const cemrrl_dds_U64Seq& s, std::vector<uint64_t>* v) {
  if (s._length == 0 || s._buffer == nullptr) {
    v->clear();
    return;
  }
  v->assign(s._buffer, s._buffer + s._length);
}

void Assign(const char* s, std::string* out) { out->assign(s != nullptr ? s : ""); }

// Unpacks Step.data by lengths. Lengths that do not add up to the data (a foreign or
// corrupt writer) leave every vector empty, which the Validator drops as kDims.
void FromC(const cemrrl_dds_Step& c, StepMsg* m) {
  m->t = c.t;
  m->policy_version = c.policy_version;
  m->terminated = c.terminated;
  m->truncated = c.truncated;
  m->outcome = static_cast<Outcome>(c.outcome);  // range checked by validate.cc
  const std::array<std::vector<float>*, kFields> fields = Fields(m);
  uint64_t total = 0;
  for (uint32_t len : c.lengths) total += len;
  const float* p = c.data._buffer;
  if (total != c.data._length || (total > 0 && p == nullptr)) {
    for (std::vector<float>* f : fields) f->clear();
    return;
  }
  for (size_t k = 0; k < kFields; ++k) {
    fields[k]->assign(p, p + c.lengths[k]);
    p += c.lengths[k];
  }
}

void FromC(const cemrrl_dds_Transition& c, TransitionMsg* m) {
  Assign(c.run_id, &m->run_id);
  m->actor_id = c.actor_id;
  m->env_id = c.env_id;
  m->episode_id = c.episode_id;
  m->actor_instance = c.actor_instance;
  FromC(c.step, &m->step);
}

void FromC(const cemrrl_dds_Trajectory& c, TrajectoryMsg* m) {
  Assign(c.run_id, &m->run_id);
  m->actor_id = c.actor_id;
  m->env_id = c.env_id;
  m->episode_id = c.episode_id;
  m->actor_instance = c.actor_instance;
  m->intrinsic_version = c.intrinsic_version;
  m->steps.resize(c.steps._length);
  for (uint32_t i = 0; i < c.steps._length; ++i) FromC(c.steps._buffer[i], &m->steps[i]);
  Assign(c.r_int, &m->r_int);
  m->beta = c.beta;
  m->novelty = c.novelty;
  m->bonus = c.bonus;
  m->entropy_term = c.entropy_term;
  m->rnd_loss = c.rnd_loss;
  m->inverse_loss = c.inverse_loss;
  m->beta_loss = c.beta_loss;
  m->score_seconds = c.score_seconds;
  m->update_seconds = c.update_seconds;
}

void FromC(const cemrrl_dds_PolicyWeights& c, PolicyWeightsMsg* m) {
  Assign(c.run_id, &m->run_id);
  m->version = c.version;
  m->architecture = c.architecture;
  m->robot_params.resize(c.robot_params._length);
  for (uint32_t i = 0; i < c.robot_params._length; ++i) {
    Assign(c.robot_params._buffer[i], &m->robot_params[i]);
  }
  m->checksum = c.checksum;
  m->instance = c.instance;
}

void FromC(const cemrrl_dds_EpisodeStats& c, EpisodeStatsMsg* m) {
  Assign(c.run_id, &m->run_id);
  m->actor_id = c.actor_id;
  m->env_id = c.env_id;
  m->episode_id = c.episode_id;
  m->outcome = static_cast<Outcome>(c.outcome);
  m->nav_time = c.nav_time;
  m->afe = c.afe;
  m->return_ext = c.return_ext;
  m->return_int = c.return_int;
  m->policy_version = c.policy_version;
  m->steps = c.steps;
}

void FromC(const cemrrl_dds_Status& c, StatusMsg* m) {
  Assign(c.run_id, &m->run_id);
  Assign(c.process_id, &m->process_id);
  Assign(c.role, &m->role);
  m->pid = c.pid;
  m->steps = c.steps;
  m->updates = c.updates;
  m->policy_version = c.policy_version;
  std::copy(std::begin(c.rejects), std::end(c.rejects), m->rejects.by_cause.begin());
  m->steps_per_s = c.steps_per_s;
  m->updates_per_s = c.updates_per_s;
  m->wait_s = c.wait_s;
  m->blocked_s = c.blocked_s;
  m->episodes = c.episodes;
  m->dropped_episodes = c.dropped_episodes;
  m->instance = c.instance;
  Assign(c.acked, &m->acked);
}

Status Write(dds_entity_t writer, const void* sample, const char* topic) {
  return FromDds(dds_write(writer, sample), std::string("dds_write on ") + topic);
}

// Takes in chunks into the cache's samples; invalid samples (dispose / unregister
// notices) are skipped.
template <typename C, typename M>
Result<size_t> TakeInto(dds_entity_t reader, TakeCache* cache, size_t max, std::vector<M>* out) {
  const size_t chunk = std::min(kTakeChunk, max);
  cache->Grow(chunk);
  size_t count = 0;
  while (count < max) {
    const size_t want = std::min(chunk, max - count);
    const dds_return_t n = dds_take(reader, cache->samples.data(), cache->infos.data(), want,
                                    static_cast<uint32_t>(want));
    if (n < 0) return FromDds(n, std::string("dds_take on ") + TopicTraits<M>::kName);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!cache->infos[i].valid_data) continue;
      if (out->size() <= count) out->emplace_back();
      FromC(*static_cast<const C*>(cache->samples[i]), &(*out)[count]);
      ++count;
    }
    if (static_cast<size_t>(n) < want) break;
  }
  out->resize(count);
  return count;
}

}  // namespace

const dds_topic_descriptor_t* Descriptor(TopicKind kind) {
  switch (kind) {
    case TopicKind::kTransition: return &cemrrl_dds_Transition_desc;
    case TopicKind::kTrajectory: return &cemrrl_dds_Trajectory_desc;
    case TopicKind::kPolicyWeights: return &cemrrl_dds_PolicyWeights_desc;
    case TopicKind::kEpisodeStats: return &cemrrl_dds_EpisodeStats_desc;
    case TopicKind::kStatus: return &cemrrl_dds_Status_desc;
  }
  return nullptr;
}

Status WriteSample(dds_entity_t writer, InstanceCache* instances, const TransitionMsg& m) {
  cemrrl_dds_Transition c{};
  c.run_id = View(m.run_id);
  c.actor_id = m.actor_id;
  c.env_id = m.env_id;
  c.episode_id = m.episode_id;
  c.actor_instance = m.actor_instance;
  instances->packed.clear();
  instances->packed.reserve(PackedSize(m.step));  // no-op after the first write
  c.step = ToC(m.step, &instances->packed);
  const uint64_t key = (uint64_t{m.actor_id} << 32) | m.env_id;
  std::vector<uint64_t>& keys = instances->keys;
  if (keys.size() < InstanceCache::kMaxRegistered &&
      std::find(keys.begin(), keys.end(), key) == keys.end()) {
    dds_instance_handle_t handle;
    CEMRRL_RETURN_IF_ERROR(FromDds(dds_register_instance(writer, &handle, &c),
                                   "dds_register_instance on cemrrl/transition"));
    keys.push_back(key);
  }
  return Write(writer, &c, TopicTraits<TransitionMsg>::kName);
}

Status WriteSample(dds_entity_t writer, const TrajectoryMsg& m) {
  size_t floats = 0;
  for (const StepMsg& s : m.steps) floats += PackedSize(s);
  std::vector<float> packed;  // all steps' floats; reserved once, the C steps point into it
  packed.reserve(floats);
  std::vector<cemrrl_dds_Step> steps;
  steps.reserve(m.steps.size());
  for (const StepMsg& s : m.steps) steps.push_back(ToC(s, &packed));
  cemrrl_dds_Trajectory c{};
  c.run_id = View(m.run_id);
  c.actor_id = m.actor_id;
  c.env_id = m.env_id;
  c.episode_id = m.episode_id;
  c.actor_instance = m.actor_instance;
  c.intrinsic_version = m.intrinsic_version;
  const auto n = static_cast<uint32_t>(steps.size());
  c.steps = dds_sequence_cemrrl_dds_Step{n, n, steps.data(), false};
  c.r_int = View(m.r_int);
  c.beta = m.beta;
  c.novelty = m.novelty;
  c.bonus = m.bonus;
  c.entropy_term = m.entropy_term;
  c.rnd_loss = m.rnd_loss;
  c.inverse_loss = m.inverse_loss;
  c.beta_loss = m.beta_loss;
  c.score_seconds = m.score_seconds;
  c.update_seconds = m.update_seconds;
  return Write(writer, &c, TopicTraits<TrajectoryMsg>::kName);
}

Status WriteSample(dds_entity_t writer, const PolicyWeightsMsg& m) {
  std::vector<cemrrl_dds_FloatSeq> params;
  params.reserve(m.robot_params.size());
  for (const std::vector<float>& p : m.robot_params) params.push_back(View(p));
  cemrrl_dds_PolicyWeights c{};
  c.run_id = View(m.run_id);
  c.version = m.version;
  c.architecture = m.architecture;
  const auto n = static_cast<uint32_t>(params.size());
  c.robot_params = dds_sequence_cemrrl_dds_FloatSeq{n, n, params.data(), false};
  c.checksum = m.checksum;
  c.instance = m.instance;
  return Write(writer, &c, TopicTraits<PolicyWeightsMsg>::kName);
}

Status WriteSample(dds_entity_t writer, const EpisodeStatsMsg& m) {
  cemrrl_dds_EpisodeStats c{};
  c.run_id = View(m.run_id);
  c.actor_id = m.actor_id;
  c.env_id = m.env_id;
  c.episode_id = m.episode_id;
  c.outcome = static_cast<uint8_t>(m.outcome);
  c.nav_time = m.nav_time;
  c.afe = m.afe;
  c.return_ext = m.return_ext;
  c.return_int = m.return_int;
  c.policy_version = m.policy_version;
  c.steps = m.steps;
  return Write(writer, &c, TopicTraits<EpisodeStatsMsg>::kName);
}

Status WriteSample(dds_entity_t writer, const StatusMsg& m) {
  cemrrl_dds_Status c{};
  c.run_id = View(m.run_id);
  c.process_id = View(m.process_id);
  c.role = View(m.role);
  c.pid = m.pid;
  c.steps = m.steps;
  c.updates = m.updates;
  c.policy_version = m.policy_version;
  std::copy(m.rejects.by_cause.begin(), m.rejects.by_cause.end(), std::begin(c.rejects));
  c.steps_per_s = m.steps_per_s;
  c.updates_per_s = m.updates_per_s;
  c.wait_s = m.wait_s;
  c.blocked_s = m.blocked_s;
  c.episodes = m.episodes;
  c.dropped_episodes = m.dropped_episodes;
  c.instance = m.instance;
  c.acked = View(m.acked);
  return Write(writer, &c, TopicTraits<StatusMsg>::kName);
}

Result<size_t> TakeSamples(dds_entity_t r, TakeCache* cache, size_t max,
                           std::vector<TransitionMsg>* out) {
  return TakeInto<cemrrl_dds_Transition>(r, cache, max, out);
}
Result<size_t> TakeSamples(dds_entity_t r, TakeCache* cache, size_t max,
                           std::vector<TrajectoryMsg>* out) {
  return TakeInto<cemrrl_dds_Trajectory>(r, cache, max, out);
}
Result<size_t> TakeSamples(dds_entity_t r, TakeCache* cache, size_t max,
                           std::vector<PolicyWeightsMsg>* out) {
  return TakeInto<cemrrl_dds_PolicyWeights>(r, cache, max, out);
}
Result<size_t> TakeSamples(dds_entity_t r, TakeCache* cache, size_t max,
                           std::vector<EpisodeStatsMsg>* out) {
  return TakeInto<cemrrl_dds_EpisodeStats>(r, cache, max, out);
}
Result<size_t> TakeSamples(dds_entity_t r, TakeCache* cache, size_t max,
                           std::vector<StatusMsg>* out) {
  return TakeInto<cemrrl_dds_Status>(r, cache, max, out);
}

}  // namespace cemrrl::idl::detail
