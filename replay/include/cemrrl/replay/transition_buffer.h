// Fixed-capacity ring of fixed-width float records (one per transition; the learner owns the
// layout) in one preallocated array, with an index of the complete episodes it holds, so the
// actor-critic learner can sample "trajectory-uniform" (docs/behaviour.md §5.5) and the
// intrinsic learner "transition-uniform" from the same storage. Not thread-safe: one learner
// thread owns it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"

namespace cemrrl::replay {

class TransitionBuffer {
 public:
  // capacity > 0 transitions of record_dim > 0 floats each; all storage is allocated here.
  TransitionBuffer(size_t capacity, size_t record_dim);

  size_t capacity() const { return capacity_; }
  size_t record_dim() const { return record_dim_; }
  // Transitions currently stored (<= capacity).
  size_t size() const { return size_; }
  // Complete, fully retained episodes available to SampleTrajectoryUniform.
  size_t num_episodes() const { return complete_.size(); }
  // Transitions ever inserted; episodes dropped from the index (evicted or with step gaps).
  uint64_t total_inserted() const { return next_pos_; }
  uint64_t dropped_episodes() const { return dropped_episodes_; }

  // Appends one step of an open episode. Steps of one episode must arrive in order
  // 0, 1, 2, ...; a gap (e.g. a lost sample) keeps the data for transition sampling but
  // drops the episode from the index. Several episodes may be open at once (interleaved
  // streams). record.size() == record_dim; inserting into an ended episode is a CHECK failure.
  void Insert(uint64_t episode_id, uint32_t step, std::span<const float> record);
  // Closes an open episode; from now on it is sampled by SampleTrajectoryUniform if it was
  // fully retained. Unknown ids (e.g. already dropped) are ignored.
  void EndEpisode(uint64_t episode_id);
  // Forgets an open episode that will never end (e.g. its actor died): its transitions stay
  // for transition sampling, it is never indexed. Unknown or ended ids are ignored.
  void AbandonEpisode(uint64_t episode_id);
  // Episodes begun but neither ended nor abandoned (each holds index bookkeeping).
  size_t num_open_episodes() const { return by_id_.size() - complete_.size(); }
  // Inserts a whole episode: records.size() == L * record_dim, L > 0, steps 0..L-1.
  void InsertEpisode(uint64_t episode_id, std::span<const float> records);

  // Eviction: once the ring overwrites a transition of an indexed episode, the whole episode
  // leaves the index (partially evicted episodes are dropped, never trimmed), so trajectory
  // samples never see evicted or half-episodes. Its surviving transitions stay sampleable by
  // SampleTransitions until overwritten.

  // n slot indices uniform over the stored transitions (with replacement) into out[0..n).
  // Requires size() > 0 and out.size() >= n. Deterministic given rng; no allocation.
  void SampleTransitions(size_t n, Rng& rng, std::span<size_t> out) const;
  // n slot indices: an indexed complete episode uniformly, then one of its steps uniformly.
  // Requires num_episodes() > 0 and out.size() >= n. Deterministic given rng; no allocation.
  void SampleTrajectoryUniform(size_t n, Rng& rng, std::span<size_t> out) const;

  // The record in slot i (i < size()); valid until the slot is overwritten.
  std::span<const float> record(size_t i) const;
  uint64_t episode_id(size_t i) const;
  uint32_t step(size_t i) const;

  // Checkpoints (format: replay/src/transition_buffer_snapshot.cc). Appends a versioned
  // binary snapshot of the occupied slots, the episode index (order kept, so sampling
  // continues bit for bit) and the counters to *out.
  void AppendSnapshot(std::string* out) const;
  // Replaces the whole state with a snapshot. Truncated / malformed bytes -> DataLoss, another
  // capacity or record_dim -> FailedPrecondition; on error the buffer is untouched.
  Status RestoreSnapshot(std::string_view snapshot);
  // The checks of RestoreSnapshot without touching the buffer.
  Status CheckSnapshot(std::string_view snapshot) const;

 private:
  struct Parsed;
  Status Parse(std::string_view snapshot, Parsed* out) const;

  struct Episode {
    uint64_t id = 0;
    std::vector<uint64_t> positions;  // logical insert positions, ascending
    bool ended = false;
    bool partial = false;           // evicted or gap: never indexed
    size_t complete_slot = 0;       // index into complete_ while indexed
  };
  size_t AllocEpisode(uint64_t id);
  void FreeEpisode(size_t e);
  void Drop(size_t e);
  void EvictSlot(size_t slot);
  size_t WriteRecord(uint64_t episode_id, uint32_t step, std::span<const float> record);

  size_t capacity_, record_dim_;
  std::vector<float> data_;            // capacity * record_dim, contiguous
  std::vector<uint64_t> slot_episode_;
  std::vector<uint32_t> slot_step_;
  size_t size_ = 0;
  uint64_t next_pos_ = 0;
  uint64_t dropped_episodes_ = 0;
  std::vector<Episode> episodes_;      // pool; freed entries keep their vectors' capacity
  std::vector<size_t> free_episodes_;
  std::unordered_map<uint64_t, size_t> by_id_;  // open or indexed episodes
  std::vector<size_t> complete_;       // pool indices of indexed episodes (swap-remove)
};

}  // namespace cemrrl::replay
