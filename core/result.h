// Result<T>: a value or an error message, for decoding and I/O.
//
// The project's error tiers (../shared/STYLE.md): a broken precondition
// throws; numeric failure in hot or templated code returns false; decoding
// and I/O return a Result whose message names the file and the position
// (byte offset, line, column) and what was wrong.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace pt {

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit on purpose
  static Result Fail(std::string message) {
    Result r;
    r.error_ = std::move(message);
    return r;
  }
  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const std::string& error() const { return error_; }
  const T& value() const& { return checked(); }
  T& value() & { return checked(); }
  T&& value() && { return std::move(checked()); }
  const T& operator*() const& { return checked(); }
  T& operator*() & { return checked(); }
  const T* operator->() const { return &checked(); }
  T* operator->() { return &checked(); }

 private:
  Result() = default;
  T& checked() {
    if (!value_) throw std::logic_error("Result::value() on an error: " + error_);
    return *value_;
  }
  const T& checked() const {
    if (!value_) throw std::logic_error("Result::value() on an error: " + error_);
    return *value_;
  }
  std::optional<T> value_;
  std::string error_;
};

// A Result with no value: success or an error message.
class [[nodiscard]] Status {
 public:
  static Status Ok() { return Status(); }
  static Status Fail(std::string message) {
    Status s;
    s.ok_ = false;
    s.error_ = std::move(message);
    return s;
  }
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const std::string& error() const { return error_; }

 private:
  bool ok_ = true;
  std::string error_;
};

}  // namespace pt
