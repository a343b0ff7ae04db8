// FNV-1a, 64 bit: the one hash behind every checksum and signature on disk and on the wire
// (checkpoints, policy files, weight messages, parameter-layout signatures). Not
// cryptographic: it catches damage and mismatches, not forgery (DDS Security does that).
#pragma once

#include <cstddef>
#include <cstdint>

namespace cemrrl {

inline constexpr uint64_t kFnv1aOffset = 0xcbf29ce484222325ULL;  // 14695981039346656037
inline constexpr uint64_t kFnv1aPrime = 0x100000001b3ULL;

// Continues the hash `h` over `size` bytes.
inline uint64_t Fnv1a64(const void* data, size_t size, uint64_t h = kFnv1aOffset) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= kFnv1aPrime;
  }
  return h;
}

// One 64-bit word at a time instead of its bytes: faster over large float buffers, and a
// different hash from Fnv1a64 of the same bytes.
inline uint64_t Fnv1a64Word(uint64_t h, uint64_t word) { return (h ^ word) * kFnv1aPrime; }

}  // namespace cemrrl
