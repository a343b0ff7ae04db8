// TransitionBuffer snapshots for checkpoints. Little-endian layout, version 1:
//   "CEMRRPLY" | u32 version | u32 reserved | u64 capacity, record_dim, size, next_pos,
//   dropped_episodes, num_episodes |
//   u64 slot_episode[size] | u32 slot_step[size] | f32 data[size * record_dim] |
//   num_episodes x { u64 id | u64 flags (1 ended, 2 partial) | u64 n | u64 positions[n] }
// Only the occupied slots are stored (slots [0, size) are exactly the filled ones, before and
// after the first wrap). Indexed episodes come first in complete_ order (the trajectory
// sampler draws complete_[k]); open ones follow sorted by id, so equal buffers give equal bytes.
#include <algorithm>
#include <bit>
#include <cstring>
#include <unordered_set>

#include "cemrrl/replay/transition_buffer.h"

namespace cemrrl::replay {

static_assert(std::endian::native == std::endian::little, "snapshots are little-endian");

struct TransitionBuffer::Parsed {
  uint64_t size = 0, next_pos = 0, dropped = 0;
  const char* slot_episode = nullptr;
  const char* slot_step = nullptr;
  const char* data = nullptr;
  struct Ep {
    uint64_t id = 0, flags = 0;
    std::vector<uint64_t> positions;
  };
  std::vector<Ep> episodes;
};

namespace {

constexpr char kMagic[8] = {'C', 'E', 'M', 'R', 'R', 'P', 'L', 'Y'};
constexpr uint32_t kVersion = 1;
constexpr uint64_t kEnded = 1, kPartial = 2;
constexpr size_t kHeaderWords = 6;

template <typename T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

void PutBytes(std::string* out, const void* p, size_t n) {
  out->append(static_cast<const char*>(p), n);
}

// Bounds-checked sequential reader over the snapshot bytes.
class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  bool Take(void* dst, size_t n) {
    if (n > in_.size() - at_) return false;
    std::memcpy(dst, in_.data() + at_, n);
    at_ += n;
    return true;
  }
  // A view of the next n bytes (no copy), or nullptr when fewer remain.
  const char* Skip(size_t n) {
    if (n > in_.size() - at_) return nullptr;
    const char* p = in_.data() + at_;
    at_ += n;
    return p;
  }
  size_t remaining() const { return in_.size() - at_; }
  size_t offset() const { return at_; }

 private:
  std::string_view in_;
  size_t at_ = 0;
};

Status Truncated(const Reader& r, const char* what) {
  return DataLoss("replay snapshot: truncated at byte " + std::to_string(r.offset()) +
                  " while reading " + what);
}

// The episode index: ids unique, flags valid, positions ascending inside the stored window
// and owned (slot_episode) by the episode that lists them.
// (A template: the parse target is TransitionBuffer's private Parsed.)
template <typename Parsed>
Status ParseEpisodes(uint64_t count, size_t capacity, Reader* r, Parsed* p) {
  // Each episode takes >= 24 bytes: a count larger than the rest is corrupt, not an allocation.
  if (count > r->remaining() / 24) return Truncated(*r, "the episode index");
  p->episodes.resize(static_cast<size_t>(count));
  std::unordered_set<uint64_t> ids;
  const uint64_t oldest = p->next_pos - p->size;
  for (auto& ep : p->episodes) {
    uint64_t n = 0;
    if (!r->Take(&ep.id, 8) || !r->Take(&ep.flags, 8) || !r->Take(&n, 8) ||
        n > r->remaining() / 8) {
      return Truncated(*r, "the episode index");
    }
    ep.positions.resize(static_cast<size_t>(n));
    r->Take(ep.positions.data(), n * 8);
    const bool ended = ep.flags & kEnded, partial = ep.flags & kPartial;
    bool ok = ids.insert(ep.id).second && ep.flags <= 3 && !(ended && partial) &&
              (partial ? n == 0 : n > 0);
    for (size_t k = 0; ok && k < n; ++k) {
      const uint64_t pos = ep.positions[k];
      ok = pos >= oldest && pos < p->next_pos && (k == 0 || pos > ep.positions[k - 1]);
      uint64_t owner = 0;
      if (ok) std::memcpy(&owner, p->slot_episode + (pos % capacity) * 8, 8);
      ok = ok && owner == ep.id;
    }
    if (!ok) return DataLoss("replay snapshot: malformed episode " + std::to_string(ep.id));
  }
  return OkStatus();
}

}  // namespace

void TransitionBuffer::AppendSnapshot(std::string* out) const {
  std::vector<size_t> open;
  for (const auto& [id, e] : by_id_) {
    if (!episodes_[e].ended) open.push_back(e);
  }
  std::sort(open.begin(), open.end(),
            [&](size_t a, size_t b) { return episodes_[a].id < episodes_[b].id; });
  size_t positions = 0;
  for (const auto& [id, e] : by_id_) positions += episodes_[e].positions.size();
  out->reserve(out->size() + 64 + size_ * (12 + 4 * record_dim_) + 24 * by_id_.size() +
               8 * positions);
  PutBytes(out, kMagic, sizeof(kMagic));
  Put<uint32_t>(out, kVersion);
  Put<uint32_t>(out, 0);
  for (uint64_t w : {uint64_t{capacity_}, uint64_t{record_dim_}, uint64_t{size_}, next_pos_,
                     dropped_episodes_, uint64_t{complete_.size() + open.size()}}) {
    Put<uint64_t>(out, w);
  }
  PutBytes(out, slot_episode_.data(), size_ * sizeof(uint64_t));
  PutBytes(out, slot_step_.data(), size_ * sizeof(uint32_t));
  PutBytes(out, data_.data(), size_ * record_dim_ * sizeof(float));
  const auto put_episode = [&](const Episode& ep) {
    Put<uint64_t>(out, ep.id);
    Put<uint64_t>(out, (ep.ended ? kEnded : 0) | (ep.partial ? kPartial : 0));
    Put<uint64_t>(out, ep.positions.size());
    PutBytes(out, ep.positions.data(), ep.positions.size() * sizeof(uint64_t));
  };
  for (size_t e : complete_) put_episode(episodes_[e]);
  for (size_t e : open) put_episode(episodes_[e]);
}

Status TransitionBuffer::Parse(std::string_view snapshot, Parsed* p) const {
  Reader r(snapshot);
  char magic[8];
  uint32_t version = 0, reserved = 0;
  if (!r.Take(magic, 8) || !r.Take(&version, 4) || !r.Take(&reserved, 4)) {
    return Truncated(r, "the header");
  }
  if (std::memcmp(magic, kMagic, 8) != 0) return DataLoss("replay snapshot: wrong magic");
  if (version != kVersion) {
    return DataLoss("replay snapshot: unknown version " + std::to_string(version));
  }
  uint64_t h[kHeaderWords];
  if (!r.Take(h, sizeof(h))) return Truncated(r, "the header");
  if (h[0] != capacity_ || h[1] != record_dim_) {
    return FailedPrecondition("replay snapshot: capacity " + std::to_string(h[0]) + " x " +
                              std::to_string(h[1]) + " floats, this buffer is " +
                              std::to_string(capacity_) + " x " + std::to_string(record_dim_));
  }
  p->size = h[2], p->next_pos = h[3], p->dropped = h[4];
  if (p->size != std::min<uint64_t>(p->next_pos, capacity_)) {
    return DataLoss("replay snapshot: size " + std::to_string(p->size) +
                    " inconsistent with " + std::to_string(p->next_pos) + " insertions");
  }
  const size_t n = static_cast<size_t>(p->size);
  p->slot_episode = r.Skip(n * sizeof(uint64_t));
  p->slot_step = p->slot_episode ? r.Skip(n * sizeof(uint32_t)) : nullptr;
  p->data = p->slot_step ? r.Skip(n * record_dim_ * sizeof(float)) : nullptr;
  if (!p->data) return Truncated(r, "the records");
  CEMRRL_RETURN_IF_ERROR(ParseEpisodes(h[5], capacity_, &r, p));
  if (r.remaining() != 0) {
    return DataLoss("replay snapshot: " + std::to_string(r.remaining()) + " trailing bytes");
  }
  return OkStatus();
}

Status TransitionBuffer::CheckSnapshot(std::string_view snapshot) const {
  Parsed p;
  return Parse(snapshot, &p);
}

Status TransitionBuffer::RestoreSnapshot(std::string_view snapshot) {
  Parsed p;
  CEMRRL_RETURN_IF_ERROR(Parse(snapshot, &p));
  const size_t n = static_cast<size_t>(p.size);
  size_ = n;
  next_pos_ = p.next_pos;
  dropped_episodes_ = p.dropped;
  std::memcpy(slot_episode_.data(), p.slot_episode, n * sizeof(uint64_t));
  std::memcpy(slot_step_.data(), p.slot_step, n * sizeof(uint32_t));
  std::memcpy(data_.data(), p.data, n * record_dim_ * sizeof(float));
  std::fill(data_.begin() + static_cast<ptrdiff_t>(n * record_dim_), data_.end(), 0.0f);
  episodes_.clear();
  free_episodes_.clear();
  by_id_.clear();
  complete_.clear();
  for (Parsed::Ep& ep : p.episodes) {
    const size_t e = AllocEpisode(ep.id);
    episodes_[e].positions = std::move(ep.positions);
    episodes_[e].partial = ep.flags & kPartial;
    if (ep.flags & kEnded) {
      episodes_[e].ended = true;
      episodes_[e].complete_slot = complete_.size();
      complete_.push_back(e);
    }
  }
  return OkStatus();
}

}  // namespace cemrrl::replay
