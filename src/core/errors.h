// Error types that decide the exit status (README "Exit status"): InputError and UsageError -> 2, anything else -> 1.
#pragma once

#include <stdexcept>
#include <string>

namespace sieve {

// A whole input that cannot be used: missing, unreadable, corrupt, a header that lies. The message names the
// file and the problem on one line.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& problem)
      : std::runtime_error(file + ": " + problem) {}
};

// Bad usage: an option value out of range, an unknown config key, an unsupported combination.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace sieve
