// World failures as values. A Status carries an error code and one line a user can act on;
// Result<T> is a value or a Status. Bugs are assertions, not Statuses.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace fringe {

enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,  // bad option value or usage: the caller can fix the call
  kBadInput,         // unreadable, corrupt or inconsistent input data
  kNotFound,         // a named file or device does not exist
  kIo,               // the environment failed: disk full, permission, device vanished
  kInternal,         // a bug surfaced as a value at an API edge
};

const char* errorCodeName(ErrorCode code);

// Process exit code for a failure: 2 for usage and bad input, 1 for runtime failures.
int exitCodeFor(ErrorCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return {}; }

  bool isOk() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return isOk(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prefixes context ("reading phase1.png: ") to the message, keeping the code.
  Status withContext(const std::string& context) const {
    if (isOk()) return *this;
    return {code_, context + ": " + message_};
  }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status invalidArgument(std::string m) { return {ErrorCode::kInvalidArgument, std::move(m)}; }
inline Status badInput(std::string m) { return {ErrorCode::kBadInput, std::move(m)}; }
// Every problem an options struct's check() found, in one line ("a; b; c"): a user fixes them
// all at once instead of one per run.
std::string joinProblems(const std::vector<std::string>& problems);
inline Status notFound(std::string m) { return {ErrorCode::kNotFound, std::move(m)}; }
inline Status ioError(std::string m) { return {ErrorCode::kIo, std::move(m)}; }
inline Status internalError(std::string m) { return {ErrorCode::kInternal, std::move(m)}; }

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Status status) : status_(std::move(status)) {  // NOLINT(google-explicit-constructor)
    assert(!status_.isOk() && "a Result built from a Status must carry an error");
  }

  bool isOk() const { return value_.has_value(); }
  explicit operator bool() const { return isOk(); }
  const Status& status() const { return status_; }

  T& value() & {
    assert(isOk());
    return *value_;
  }
  const T& value() const& {
    assert(isOk());
    return *value_;
  }
  T&& value() && {
    assert(isOk());
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace fringe

// Returns early from the enclosing function when a Status-producing expression fails.
#define FRINGE_RETURN_IF_ERROR(expr)              \
  do {                                            \
    ::fringe::Status fringe_status_ = (expr);     \
    if (!fringe_status_.isOk()) return fringe_status_; \
  } while (false)
