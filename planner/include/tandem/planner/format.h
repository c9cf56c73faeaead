#pragma once
// printf-style formatting into a std::string, for messages and summary lines.
#include <string>

namespace tandem::planner {

/// The text `fmt` formats with the arguments (printf rules), whatever its length.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace tandem::planner
