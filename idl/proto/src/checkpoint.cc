#include "cemrrl/idl/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <google/protobuf/io/coded_stream.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string_view>
#include "cemrrl/base/hash.h"

namespace cemrrl::idl {

namespace {

constexpr char kMagic[8] = {'C', 'E', 'M', 'R', 'C', 'K', 'P', 'T'};
constexpr uint32_t kHeaderVersion = 1;
constexpr size_t kHeaderSize = 32;

void PutLe(std::string* out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

uint64_t GetLe(std::string_view in, size_t at, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    v |= static_cast<uint64_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  }
  return v;
}

Status IoError(const std::string& what, const std::string& path) {
  return Internal("checkpoint " + path + ": " + what + ": " + std::strerror(errno));
}

// Writes all of `bytes` to fd.
bool WriteAll(int fd, std::string_view bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// Writes header then payload (separately: no copy of a large payload) and fsyncs; the fd
// is always closed.
Status WriteAndSync(const std::string& path, std::string_view header, std::string_view payload) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return IoError("open", path);
  if (!WriteAll(fd, header) || !WriteAll(fd, payload)) {
    const Status s = IoError("write", path);
    ::close(fd);
    return s;
  }
  if (::fsync(fd) != 0) {
    const Status s = IoError("fsync", path);
    ::close(fd);
    return s;
  }
  if (::close(fd) != 0) return IoError("close", path);
  return OkStatus();
}

// The rename is durable only once the directory entry is synced.
void SyncParentDir(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

Status WriteCheckpointAtomic(const std::string& path, const proto::Checkpoint& checkpoint) {
  // protobuf messages are limited to 2 GiB (int sizes); say so instead of failing opaquely.
  const size_t estimate = checkpoint.ByteSizeLong();
  if (estimate > static_cast<size_t>(INT_MAX) - 16) {
    return FailedPrecondition("checkpoint " + path + ": payload of " + std::to_string(estimate) +
                              " bytes exceeds protobuf's 2 GiB limit (set "
                              "train.checkpoint_replay=false or shrink the replays)");
  }
  std::string payload;
  if (checkpoint.has_format_version()) {
    if (!checkpoint.SerializeToString(&payload)) {
      return Internal("checkpoint " + path + ": serialization failed");
    }
  } else {
    proto::Checkpoint copy = checkpoint;
    copy.set_format_version(kCheckpointFormatVersion);
    if (!copy.SerializeToString(&payload)) {
      return Internal("checkpoint " + path + ": serialization failed");
    }
  }
  std::string header(kMagic, sizeof(kMagic));
  PutLe(&header, kHeaderVersion, 4);
  PutLe(&header, 0, 4);
  PutLe(&header, payload.size(), 8);
  PutLe(&header, Fnv1a64(payload.data(), payload.size()), 8);
  const std::string tmp = path + ".tmp";
  // A failed write must not leave its partial file behind: on a full disk it holds the
  // space the next checkpoint needs.
  Status written = WriteAndSync(tmp, header, payload);
  if (written.ok() && std::rename(tmp.c_str(), path.c_str()) != 0) {
    written = IoError("rename from " + tmp, path);
  }
  if (!written.ok()) {
    ::unlink(tmp.c_str());
    return written;
  }
  SyncParentDir(path);
  return OkStatus();
}

Result<proto::Checkpoint> ReadCheckpoint(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return NotFound("checkpoint " + path + ": not found");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("checkpoint " + path + ": cannot open for reading");
  const std::string where = "checkpoint " + path + ": ";
  // One sized read (checkpoints with replays reach hundreds of MB).
  std::string bytes(static_cast<size_t>(std::filesystem::file_size(path, ec)), '\0');
  if (ec || !in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) {
    return DataLoss(where + "read failed");
  }
  if (bytes.size() < kHeaderSize) {
    return DataLoss(where + "truncated header (" + std::to_string(bytes.size()) + " of " +
                    std::to_string(kHeaderSize) + " bytes)");
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return DataLoss(where + "wrong magic (not a CEMRRL checkpoint)");
  }
  const uint64_t header_version = GetLe(bytes, 8, 4);
  if (header_version != kHeaderVersion) {
    return DataLoss(where + "unknown header version " + std::to_string(header_version));
  }
  const uint64_t length = GetLe(bytes, 16, 8);
  const uint64_t have = bytes.size() - kHeaderSize;
  if (length != have) {
    return DataLoss(where + "payload length " + std::to_string(have) + " bytes, header says " +
                    std::to_string(length) + (have < length ? " (truncated)" : ""));
  }
  const std::string_view payload(bytes.data() + kHeaderSize, have);
  if (Fnv1a64(payload.data(), payload.size()) != GetLe(bytes, 24, 8)) {
    return DataLoss(where + "checksum mismatch (corrupt payload)");
  }
  if (payload.size() > static_cast<size_t>(INT_MAX)) {
    return DataLoss(where + "payload of " + std::to_string(payload.size()) +
                    " bytes exceeds protobuf's 2 GiB limit");
  }
  // An explicit stream with the total-bytes limit raised to the 2 GiB maximum: older
  // protobuf defaults refuse messages over 64 MB, and replay snapshots are larger.
  google::protobuf::io::CodedInputStream stream(reinterpret_cast<const uint8_t*>(payload.data()),
                                                static_cast<int>(payload.size()));
  stream.SetTotalBytesLimit(INT_MAX);
  proto::Checkpoint checkpoint;
  if (!checkpoint.ParseFromCodedStream(&stream) || !stream.ConsumedEntireMessage()) {
    return DataLoss(where + "payload does not parse as cemrrl.proto.Checkpoint");
  }
  if (checkpoint.format_version() > kCheckpointFormatVersion) {
    return FailedPrecondition(where + "format_version " +
                              std::to_string(checkpoint.format_version()) +
                              " is newer than supported " +
                              std::to_string(kCheckpointFormatVersion));
  }
  return checkpoint;
}

proto::RngState RngStateToProto(const std::string& name, const Rng::Snapshot& snap) {
  proto::RngState state;
  state.set_name(name);
  for (uint64_t w : snap.s) state.add_s(w);
  state.set_have_spare(snap.have_spare);
  state.set_spare(snap.spare);
  return state;
}

Result<Rng::Snapshot> RngStateFromProto(const proto::RngState& state) {
  if (state.s_size() != 4) {
    return DataLoss("rng state \"" + state.name() + "\": " + std::to_string(state.s_size()) +
                    " words, expected 4");
  }
  Rng::Snapshot snap{};
  for (int i = 0; i < 4; ++i) snap.s[static_cast<size_t>(i)] = state.s(i);
  snap.have_spare = state.have_spare();
  snap.spare = state.spare();
  return snap;
}

}  // namespace cemrrl::idl
