#pragma once
#include <chrono>
#include <cstdio>
#include <string>

#include "tandem/planner/executor.h"

namespace tandem::client {

/// Progress on stderr: a redrawn bar on a terminal, one plain line per stage change otherwise.
class TerminalProgress final : public planner::ProgressSink {
 public:
  explicit TerminalProgress(std::FILE* out = stderr);
  ~TerminalProgress() override;
  void progress(const std::string& stage, double fraction, const std::string& message) override;

 private:
  std::FILE* out_;
  bool tty_;
  bool bar_open_ = false;
  std::string last_stage_;
};

}  // namespace tandem::client
