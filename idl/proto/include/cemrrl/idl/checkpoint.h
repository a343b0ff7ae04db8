// Checkpoint files (idl/proto/checkpoint.proto). On disk: a 32-byte little-endian header
// [magic "CEMRCKPT" | u32 header version | u32 reserved | u64 payload length |
//  u64 FNV-1a-64 of the payload] followed by the serialized Checkpoint.
#pragma once

#include <cstdint>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/base/rng.h"
#include "cemrrl/proto/checkpoint.pb.h"

namespace cemrrl::idl {

inline constexpr uint32_t kCheckpointFormatVersion = 1;

// Writes `path`.tmp, fsyncs it, renames it over `path` and fsyncs the directory, so a crash
// leaves either the old or the new checkpoint. Sets format_version if unset.
// I/O failure -> Internal naming the file and errno text.
Status WriteCheckpointAtomic(const std::string& path, const proto::Checkpoint& checkpoint);

// Missing -> NotFound; short file, wrong magic, length or checksum mismatch, unparsable
// payload -> DataLoss; a newer format_version -> FailedPrecondition. Messages name the file.
Result<proto::Checkpoint> ReadCheckpoint(const std::string& path);

// cemrrl::Rng::Snapshot <-> RngState. FromProto refuses a state without exactly 4 words.
proto::RngState RngStateToProto(const std::string& name, const Rng::Snapshot& snap);
Result<Rng::Snapshot> RngStateFromProto(const proto::RngState& state);

}  // namespace cemrrl::idl
