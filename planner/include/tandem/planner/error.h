#pragma once
#include <stdexcept>
#include <string>

namespace tandem::planner {

/// Bad input (a file, a part, a field): the message says what, where, and expected vs got.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tandem::planner
