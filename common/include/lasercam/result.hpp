// The value-or-error type used across the project: a fallible call returns Result<T>, whose
// error says what went wrong and where (file, field, line, device), ready to log or print.
#pragma once

#include <string>
#include <utility>

#include <tl/expected.hpp>

namespace lasercam {

struct Error {
  std::string message;

  Error() = default;
  explicit Error(std::string msg) : message(std::move(msg)) {}

  // Prefixes context: Error("bad CRC").context("/dev/ttyS0") -> "/dev/ttyS0: bad CRC".
  [[nodiscard]] Error context(const std::string& where) const {
    return Error(where + ": " + message);
  }
};

template <typename T>
using Result = tl::expected<T, Error>;

// Shorthand for the error branch: `return fail("no reply from ", port);`.
template <typename... Parts>
[[nodiscard]] tl::unexpected<Error> fail(Parts&&... parts) {
  std::string msg;
  (msg.append(std::forward<Parts>(parts)), ...);
  return tl::unexpected<Error>(Error(std::move(msg)));
}

// For Result<void>: `return ok();`.
[[nodiscard]] inline Result<void> ok() { return {}; }

}  // namespace lasercam
