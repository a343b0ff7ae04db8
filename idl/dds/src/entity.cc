#include "cemrrl/idl/entity.h"

#include <dds/dds.h>

#include <string>

namespace cemrrl::idl::detail {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Reset();
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

void Entity::Reset() {
  // A negative result means the parent was deleted first, which already freed us.
  if (handle_ > 0) (void)dds_delete(handle_);
  handle_ = 0;
}

std::string GuidHex(const uint8_t (&bytes)[16]) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  for (const uint8_t b : bytes) {
    hex += kDigits[b >> 4];
    hex += kDigits[b & 15];
  }
  return hex;
}

Status FromDds(int32_t rc, std::string_view what) {
  if (rc >= 0) return OkStatus();
  std::string message = std::string(what) + ": " + dds_strretcode(rc);
  switch (rc) {
    case DDS_RETCODE_TIMEOUT:
    case DDS_RETCODE_OUT_OF_RESOURCES:
    case DDS_RETCODE_NOT_ENABLED:
      return Unavailable(std::move(message));
    case DDS_RETCODE_BAD_PARAMETER:
    case DDS_RETCODE_INCONSISTENT_POLICY:
    case DDS_RETCODE_IMMUTABLE_POLICY:
      return InvalidArgument(std::move(message));
    case DDS_RETCODE_PRECONDITION_NOT_MET:
    case DDS_RETCODE_ALREADY_DELETED:
    case DDS_RETCODE_ILLEGAL_OPERATION:
      return FailedPrecondition(std::move(message));
    default:
      return Internal(std::move(message));
  }
}

}  // namespace cemrrl::idl::detail
