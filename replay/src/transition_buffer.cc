#include "cemrrl/replay/transition_buffer.h"

#include <algorithm>

#include "cemrrl/base/check.h"

namespace cemrrl::replay {

TransitionBuffer::TransitionBuffer(size_t capacity, size_t record_dim)
    : capacity_(capacity),
      record_dim_(record_dim),
      data_(capacity * record_dim, 0.0f),
      slot_episode_(capacity, 0),
      slot_step_(capacity, 0) {
  CEMRRL_CHECK(capacity > 0);
  CEMRRL_CHECK(record_dim > 0);
  by_id_.reserve(1024);
}

size_t TransitionBuffer::AllocEpisode(uint64_t id) {
  size_t e;
  if (!free_episodes_.empty()) {
    e = free_episodes_.back();
    free_episodes_.pop_back();
  } else {
    e = episodes_.size();
    episodes_.emplace_back();
  }
  Episode& ep = episodes_[e];
  ep.id = id;
  ep.positions.clear();
  ep.ended = false;
  ep.partial = false;
  by_id_[id] = e;
  return e;
}

void TransitionBuffer::FreeEpisode(size_t e) {
  by_id_.erase(episodes_[e].id);
  episodes_[e].positions.clear();
  free_episodes_.push_back(e);
}

// Removes episode e from the index. An ended episode is forgotten entirely; an open one stays
// known as partial so its remaining steps are stored but never indexed.
void TransitionBuffer::Drop(size_t e) {
  Episode& ep = episodes_[e];
  ++dropped_episodes_;
  if (ep.ended) {
    const size_t k = ep.complete_slot;
    complete_[k] = complete_.back();
    episodes_[complete_[k]].complete_slot = k;
    complete_.pop_back();
    FreeEpisode(e);
    return;
  }
  ep.partial = true;
  ep.positions.clear();
}

// Called before slot is overwritten: the episode owning the old transition (if still
// indexed) loses data, so it leaves the index (drop, never trim).
void TransitionBuffer::EvictSlot(size_t slot) {
  const auto it = by_id_.find(slot_episode_[slot]);
  if (it == by_id_.end()) return;
  const Episode& ep = episodes_[it->second];
  const uint64_t evicted_pos = next_pos_ - capacity_;
  if (ep.partial || ep.positions.empty() || ep.positions.front() > evicted_pos) return;
  Drop(it->second);
}

size_t TransitionBuffer::WriteRecord(uint64_t episode_id, uint32_t step,
                                     std::span<const float> record) {
  CEMRRL_CHECK_MSG(record.size() == record_dim_, "record has %zu floats, expected %zu",
                   record.size(), record_dim_);
  const size_t slot = static_cast<size_t>(next_pos_ % capacity_);
  if (size_ == capacity_) EvictSlot(slot);
  std::copy(record.begin(), record.end(), data_.begin() + slot * record_dim_);
  slot_episode_[slot] = episode_id;
  slot_step_[slot] = step;
  ++next_pos_;
  size_ = std::min(size_ + 1, capacity_);
  return slot;
}

void TransitionBuffer::Insert(uint64_t episode_id, uint32_t step, std::span<const float> record) {
  // Resolve the episode before writing: the write may evict this very episode's oldest step.
  auto it = by_id_.find(episode_id);
  size_t e;
  if (it == by_id_.end()) {
    e = AllocEpisode(episode_id);
    if (step != 0) Drop(e);  // a fragment (its start was lost or evicted)
  } else {
    e = it->second;
    CEMRRL_CHECK_MSG(!episodes_[e].ended, "insert into ended episode %llu",
                     static_cast<unsigned long long>(episode_id));
    if (!episodes_[e].partial && step != episodes_[e].positions.size()) Drop(e);  // gap
  }
  const uint64_t pos = next_pos_;
  WriteRecord(episode_id, step, record);
  // The pool index is stable even if WriteRecord dropped this (open) episode.
  if (!episodes_[e].partial) episodes_[e].positions.push_back(pos);
}

void TransitionBuffer::EndEpisode(uint64_t episode_id) {
  const auto it = by_id_.find(episode_id);
  if (it == by_id_.end()) return;
  const size_t e = it->second;
  Episode& ep = episodes_[e];
  if (ep.ended) return;
  if (ep.partial || ep.positions.empty()) {
    FreeEpisode(e);
    return;
  }
  ep.ended = true;
  ep.complete_slot = complete_.size();
  complete_.push_back(e);
}

void TransitionBuffer::AbandonEpisode(uint64_t episode_id) {
  const auto it = by_id_.find(episode_id);
  if (it == by_id_.end() || episodes_[it->second].ended) return;
  if (!episodes_[it->second].partial) ++dropped_episodes_;
  FreeEpisode(it->second);
}

void TransitionBuffer::InsertEpisode(uint64_t episode_id, std::span<const float> records) {
  CEMRRL_CHECK(!records.empty() && records.size() % record_dim_ == 0);
  const size_t len = records.size() / record_dim_;
  for (size_t t = 0; t < len; ++t) {
    Insert(episode_id, static_cast<uint32_t>(t), records.subspan(t * record_dim_, record_dim_));
  }
  EndEpisode(episode_id);
}

void TransitionBuffer::SampleTransitions(size_t n, Rng& rng, std::span<size_t> out) const {
  CEMRRL_CHECK(size_ > 0);
  CEMRRL_CHECK(out.size() >= n);
  // Before the first wrap the filled slots are [0, size); after it, all slots.
  for (size_t k = 0; k < n; ++k) out[k] = static_cast<size_t>(rng.UniformInt(size_));
}

void TransitionBuffer::SampleTrajectoryUniform(size_t n, Rng& rng, std::span<size_t> out) const {
  CEMRRL_CHECK(!complete_.empty());
  CEMRRL_CHECK(out.size() >= n);
  for (size_t k = 0; k < n; ++k) {
    const Episode& ep = episodes_[complete_[rng.UniformInt(complete_.size())]];
    const uint64_t pos = ep.positions[rng.UniformInt(ep.positions.size())];
    out[k] = static_cast<size_t>(pos % capacity_);
  }
}

std::span<const float> TransitionBuffer::record(size_t i) const {
  CEMRRL_CHECK(i < size_);
  return std::span<const float>(data_.data() + i * record_dim_, record_dim_);
}

uint64_t TransitionBuffer::episode_id(size_t i) const {
  CEMRRL_CHECK(i < size_);
  return slot_episode_[i];
}

uint32_t TransitionBuffer::step(size_t i) const {
  CEMRRL_CHECK(i < size_);
  return slot_step_[i];
}

}  // namespace cemrrl::replay
