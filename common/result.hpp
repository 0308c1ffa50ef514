#pragma once
// Vocabulary types every module may use (header only, no dependencies): an expected outcome
// such as bad input is a value, not an exception (STYLE.md, after OMPL's PlannerStatus and
// MCAP's Status). The message names the input and the position: "scene.ply: face 12: index 9001
// out of range (90627 vertices)".

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace semexp {

enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,  // bad configuration or parameters
  kBadInput,         // a malformed file, log or image
  kNotFound,         // a missing file, topic, instance
  kIo,               // the operating system refused a read or write
  kUnsupported,      // e.g. a newer log major version
  kCorrupt,          // a checksum mismatch or damaged structure
  kInternal,
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return {}; }

  bool is_ok() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status error(ErrorCode code, std::string message) { return {code, std::move(message)}; }

// Either a value or a non-ok Status.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) {}  // NOLINT: must not be ok

  bool is_ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return is_ok(); }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  Status status() const { return is_ok() ? Status::ok() : std::get<Status>(v_); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace semexp
