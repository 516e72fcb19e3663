// Error types. InputError: the case file or the command line is wrong (names key, value, expectation).
// RuntimeError: the run itself failed (instability, I/O).
#pragma once

#include <stdexcept>
#include <string>

namespace dlsm {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Always-on invariant check (not compiled out in release builds).
#define DLSM_CHECK(cond, msg)                                                                \
  do {                                                                                       \
    if (!(cond)) throw ::dlsm::RuntimeError(std::string("internal check failed: ") + (msg)); \
  } while (0)

}  // namespace dlsm
