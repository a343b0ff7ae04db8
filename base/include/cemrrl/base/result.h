// Project-wide result type for fallible operations (configuration, I/O, transport,
// checkpoints). An error carries a code and a one-line message that names the bad value
// and where it came from, e.g. "configs/x.pbtxt:12: field sac.batch_size: must be > 0".
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace cemrrl {

enum class ErrorCode {
  kInvalidArgument,  // bad configuration, flag or scenario string
  kNotFound,         // missing file, unknown name
  kDataLoss,         // truncated / corrupt file or sample
  kFailedPrecondition,  // e.g. architecture fingerprint mismatch
  kUnavailable,      // transport not ready, timeout
  kInternal,
};

const char* ErrorCodeName(ErrorCode code);

class Status {
 public:
  Status() = default;  // OK
  Status(ErrorCode code, std::string message) : error_(Error{code, std::move(message)}) {}

  bool ok() const { return !error_.has_value(); }
  ErrorCode code() const { return error_ ? error_->code : ErrorCode::kInternal; }
  // Empty for OK.
  const std::string& message() const {
    static const std::string kEmpty;
    return error_ ? error_->message : kEmpty;
  }
  // "INVALID_ARGUMENT: message" or "OK".
  std::string ToString() const;

 private:
  struct Error {
    ErrorCode code;
    std::string message;
  };
  std::optional<Error> error_;
};

inline Status OkStatus() { return {}; }
inline Status InvalidArgument(std::string m) { return {ErrorCode::kInvalidArgument, std::move(m)}; }
inline Status NotFound(std::string m) { return {ErrorCode::kNotFound, std::move(m)}; }
inline Status DataLoss(std::string m) { return {ErrorCode::kDataLoss, std::move(m)}; }
inline Status FailedPrecondition(std::string m) {
  return {ErrorCode::kFailedPrecondition, std::move(m)};
}
inline Status Unavailable(std::string m) { return {ErrorCode::kUnavailable, std::move(m)}; }
inline Status Internal(std::string m) { return {ErrorCode::kInternal, std::move(m)}; }

// Either a value or a non-OK Status.
template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}            // NOLINT(implicit)
  Result(Status status) : v_(std::move(status)) {}     // NOLINT(implicit); must be non-OK

  bool ok() const { return std::holds_alternative<T>(v_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Status> v_;
};

inline const char* ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument: return "INVALID_ARGUMENT";
    case ErrorCode::kNotFound: return "NOT_FOUND";
    case ErrorCode::kDataLoss: return "DATA_LOSS";
    case ErrorCode::kFailedPrecondition: return "FAILED_PRECONDITION";
    case ErrorCode::kUnavailable: return "UNAVAILABLE";
    case ErrorCode::kInternal: return "INTERNAL";
  }
  return "UNKNOWN";
}

inline std::string Status::ToString() const {
  if (ok()) return "OK";
  return std::string(ErrorCodeName(error_->code)) + ": " + error_->message;
}

}  // namespace cemrrl

// Propagate a non-OK Status from an expression returning Status.
#define CEMRRL_RETURN_IF_ERROR(expr)               \
  do {                                             \
    ::cemrrl::Status cemrrl_status_ = (expr);      \
    if (!cemrrl_status_.ok()) return cemrrl_status_; \
  } while (0)

#define CEMRRL_CONCAT_INNER_(a, b) a##b
#define CEMRRL_CONCAT_(a, b) CEMRRL_CONCAT_INNER_(a, b)
// CEMRRL_ASSIGN_OR_RETURN(auto x, MakeX()); — returns the Status on error.
#define CEMRRL_ASSIGN_OR_RETURN(lhs, expr) \
  CEMRRL_ASSIGN_OR_RETURN_IMPL_(CEMRRL_CONCAT_(cemrrl_result_, __LINE__), lhs, expr)
#define CEMRRL_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                  \
  if (!tmp.ok()) return tmp.status();                 \
  lhs = std::move(tmp).value()
