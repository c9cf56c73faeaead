#pragma once
// The `tandem` commands that talk to a daemon: submit, status, watch, cancel, list, fetch.
#include <CLI/CLI.hpp>

#include <memory>

namespace tandem::client {

/// Registers the daemon commands on `app`; run_daemon_command() runs whichever of them was parsed.
class DaemonCommands {
 public:
  explicit DaemonCommands(CLI::App& app);
  ~DaemonCommands();
  /// True when one of these commands was given.
  bool parsed() const;
  /// Runs the parsed command; returns the exit code (0 ok, 1 job failed or client error).
  int run();

 private:
  struct Options;
  std::unique_ptr<Options> o_;
};

}  // namespace tandem::client
