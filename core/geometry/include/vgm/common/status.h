// Status and StatusOr: how vgm reports bad input and unsolvable requests.
//
// Broken invariants abort (VGM_CHECK); anything a user can cause returns a Status, which the
// edges turn into an exit code or a grpc::Status.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace vgm {

enum class StatusCode {
  kOk = 0,
  kInvalidInput,  // malformed file, bad value, violated limit: exit code 2
  kNoSolution,    // well-formed request without an answer (out of reach or view): exit code 3
  kInternal,      // a bug or an environment failure: exit code 1
  // A well-formed request the current state refuses (a stale proposal, a sol already taken, a
  // decision already made): exit code 4. Only the ground server and vgmctl produce it.
  kConflict,
  // The request names a record that does not exist (a target, a proposal, an image): exit
  // code 2, like any other bad input; NOT_FOUND on the wire.
  kNotFound,
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prefixes the message with context, e.g. the file and line the value came from.
  Status WithContext(const std::string& context) const {
    if (ok()) return *this;
    return Status(code_, context + ": " + message_);
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidInput(std::string message) {
  return {StatusCode::kInvalidInput, std::move(message)};
}
inline Status NoSolution(std::string message) {
  return {StatusCode::kNoSolution, std::move(message)};
}
inline Status Internal(std::string message) { return {StatusCode::kInternal, std::move(message)}; }
inline Status Conflict(std::string message) { return {StatusCode::kConflict, std::move(message)}; }
inline Status NotFound(std::string message) { return {StatusCode::kNotFound, std::move(message)}; }

// Process exit code for a status, as docs/interfaces.md §5 fixes them.
inline int ExitCode(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kInvalidInput:
    case StatusCode::kNotFound:
      return 2;
    case StatusCode::kNoSolution:
      return 3;
    case StatusCode::kInternal:
      return 1;
    case StatusCode::kConflict:
      return 4;
  }
  return 1;
}

[[noreturn]] inline void CheckFailed(const char* file, int line, const char* condition) {
  std::fprintf(stderr, "%s:%d: invariant violated: %s\n", file, line, condition);
  std::abort();
}

#define VGM_CHECK(condition) \
  ((condition) ? static_cast<void>(0) : ::vgm::CheckFailed(__FILE__, __LINE__, #condition))

// A value or the Status that explains why there is none.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT(google-explicit-constructor)
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT(google-explicit-constructor)
    VGM_CHECK(!status_.ok());
  }

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  const T& value() const& {
    VGM_CHECK(ok());
    return *value_;
  }
  T& value() & {
    VGM_CHECK(ok());
    return *value_;
  }
  T&& value() && {
    VGM_CHECK(ok());
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace vgm

// Returns early from a function returning Status or StatusOr when `expr` is not ok.
#define VGM_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::vgm::Status vgm_status_ = (expr);        \
    if (!vgm_status_.ok()) return vgm_status_; \
  } while (false)

#define VGM_CONCAT_INNER(a, b) a##b
#define VGM_CONCAT(a, b) VGM_CONCAT_INNER(a, b)
#define VGM_ASSIGN_OR_RETURN(lhs, expr) \
  VGM_ASSIGN_OR_RETURN_IMPL(VGM_CONCAT(vgm_statusor_, __LINE__), lhs, expr)
#define VGM_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()
