// What an operation of the service (server/service.hpp) gives back: its
// result, or an error of a small closed set of kinds with the reason. The
// kinds say what went wrong, not how a protocol spells it: only the HTTP
// routes (server/routes.cpp) map a kind to a status, in one table.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "sim/params.hpp"

namespace usv::server {

enum class ErrorKind {
  kInvalid,       // the request is malformed or a value is out of range
  kNotFound,      // no such session, sweep or lesson
  kUnauthorized,  // a change without a token
  kForbidden,     // a token that is not the one of what it would change
  kConflict,      // not possible in the state it is in (no comparison to swap, ...)
  kBusy,          // the server is at one of its limits (sessions, streams, jobs)
  kClientLimit,   // one client is at its own limit (its sweeps)
  kTooLarge,      // more than the server takes at once
};

struct Error {
  ErrorKind kind = ErrorKind::kInvalid;
  std::string message;
  std::string key;                 // the field at fault, if one is
  std::vector<ParamError> params;  // parameter errors, each with its key (then `message` is empty)

  static Error invalid(std::string message, std::string key = "") {
    return {ErrorKind::kInvalid, std::move(message), std::move(key), {}};
  }
  static Error of(ErrorKind kind, std::string message) { return {kind, std::move(message), "", {}}; }
  static Error parameters(std::vector<ParamError> errors) { return {ErrorKind::kInvalid, "", "", std::move(errors)}; }
};

// A result or an error. An empty result is Outcome<Done>.
template <class T>
class Outcome {
 public:
  Outcome(T value) : v_(std::move(value)) {}  // NOLINT: implicit, like std::expected
  Outcome(Error error) : v_(std::move(error)) {}  // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() { return std::get<0>(v_); }
  const T& value() const { return std::get<0>(v_); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

struct Done {};

// The error of a list of parameter errors, or nullopt when it is empty.
inline std::optional<Error> parameter_error(std::vector<ParamError> errors) {
  if (errors.empty()) return std::nullopt;
  return Error::parameters(std::move(errors));
}

}  // namespace usv::server
