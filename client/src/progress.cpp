#include "progress.h"

#include <unistd.h>

#include <algorithm>

namespace tandem::client {

TerminalProgress::TerminalProgress(std::FILE* out) : out_(out), tty_(isatty(fileno(out)) != 0) {}

TerminalProgress::~TerminalProgress() {
  if (bar_open_) std::fputc('\n', out_);
}

void TerminalProgress::progress(const std::string& stage, double fraction, const std::string& message) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  if (!tty_) {
    // Plain lines for logs: one per stage start and one per stage end.
    if (stage != last_stage_ || fraction >= 1.0)
      std::fprintf(out_, "%-10s %3d%%  %s\n", stage.c_str(), static_cast<int>(fraction * 100), message.c_str());
    last_stage_ = fraction >= 1.0 ? "" : stage;
    std::fflush(out_);
    return;
  }
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::fprintf(out_, "\r\033[K%-10s [%s%s] %3d%%  %s", stage.c_str(), std::string(filled, '#').c_str(),
               std::string(kWidth - filled, ' ').c_str(), static_cast<int>(fraction * 100), message.c_str());
  bar_open_ = true;
  if (fraction >= 1.0) {
    std::fputc('\n', out_);
    bar_open_ = false;
  }
  std::fflush(out_);
}

}  // namespace tandem::client
