// Owning handle of one Cyclone DDS entity, and Cyclone return codes as cemrrl::Status.
// Internal building block of participant.h / topic.h; callers rarely need it directly.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "cemrrl/base/result.h"

namespace cemrrl::idl::detail {

// Move-only; deletes the entity (and so its children) on destruction. Deleting an entity
// whose parent is already gone is harmless. Handle 0 means empty.
class Entity {
 public:
  Entity() = default;
  explicit Entity(int32_t handle) : handle_(handle) {}
  ~Entity() { Reset(); }
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  int32_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  void Reset();

 private:
  int32_t handle_ = 0;
};

// OK for rc >= 0; else a Status "<what>: <dds_strretcode>" with timeouts as kUnavailable,
// bad parameters as kInvalidArgument and the rest as kInternal.
Status FromDds(int32_t rc, std::string_view what);

// A DDS GUID's 16 bytes as 32 lowercase hex digits.
std::string GuidHex(const uint8_t (&bytes)[16]);

}  // namespace cemrrl::idl::detail
