#pragma once
#include <stdexcept>
#include <string>

namespace tandem::planner {

/// Bad input (a file, a part, a field): the message says what, where, and expected vs got. Input bytes quoted in it
/// that are not valid UTF-8, and control characters, appear as \xNN: the message goes into report.json and DDS
/// strings as it is (a JSON parser's "last read: '\xff'" once made the report writer throw instead).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(printable(what)) {}

  /// `text` with every byte that is not part of a valid UTF-8 sequence, or is a control character, as \xNN.
  static std::string printable(const std::string& text);
};

/// A document of another format (an older tandem's checkpoint, say): bad input to a reader, and a stage checkpoint
/// the pipeline runs again instead of misreading it.
class FormatError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace tandem::planner
