#pragma once
// Helpers of the integration tests that run a real tandemd: the daemon child process, per-test DDS domains, client
// settings. Every wait here is bounded so a failure cannot hang CI.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "tandem/client/client.h"
#include "test_helpers.h"

namespace tandem::test {

using namespace std::chrono_literals;

inline constexpr auto kJobTimeout = 60s;

/// A distinct domain per test process (ctest runs every test in its own process), away from the default 0.
inline int test_domain() { return 20 + static_cast<int>(getpid() % 200); }

/// One tandemd child process; killed with SIGKILL at destruction if still running. `extra_args` are appended to
/// its command line (e.g. --security DIR), `env` is set in its environment (e.g. the TANDEM_TEST_PAUSE_STAGE hook).
class Daemon {
 public:
  Daemon(std::filesystem::path data_dir, int domain, int workers = 2, std::vector<std::string> extra_args = {},
         std::vector<std::pair<std::string, std::string>> env = {})
      : data_dir_(std::move(data_dir)),
        domain_(domain),
        workers_(workers),
        extra_args_(std::move(extra_args)),
        env_(std::move(env)) {
    start();
  }
  ~Daemon() {
    kill9();
    if (::testing::Test::HasFailure()) {  // the daemon's side of a failure
      std::ifstream in(data_dir_.parent_path() / "tandemd.log");
      std::cerr << "---- tandemd log ----\n" << in.rdbuf() << "---------------------\n";
    }
  }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  void start() {
    const std::string bin = std::string(TANDEM_BIN_DIR) + "/tandemd";
    const std::string log = (data_dir_.parent_path() / "tandemd.log").string();
    std::vector<std::string> args{bin, "--data-dir", data_dir_.string(), "--domain", std::to_string(domain_),
                                  "--workers", std::to_string(workers_)};
    args.insert(args.end(), extra_args_.begin(), extra_args_.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      std::freopen(log.c_str(), "a", stderr);
      for (const auto& [k, v] : env_) setenv(k.c_str(), v.c_str(), 1);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
  }
  void kill9() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  /// SIGTERM, then the exit code (-1 if it did not exit within 30 s; it is then killed).
  int terminate() {
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 300; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(100ms);
    }
    kill9();
    return -1;
  }
  int domain() const { return domain_; }
  const std::filesystem::path& data_dir() const { return data_dir_; }

 private:
  std::filesystem::path data_dir_;
  int domain_, workers_;
  std::vector<std::string> extra_args_;
  std::vector<std::pair<std::string, std::string>> env_;
  pid_t pid_ = -1;
};

/// The last whitespace-separated word of `s` (the CLI prints job ids and state words last).
inline std::string last_word(const std::string& s) {
  const auto end = s.find_last_not_of(" \n");
  const auto begin = s.find_last_of(" \n", end);
  return s.substr(begin + 1, end - begin);
}

/// Client settings that reach `d`.
inline client::Client::Settings settings_for(const Daemon& d) {
  client::Client::Settings s;
  s.domain = d.domain();
  return s;
}

/// A load-only request for the peg example (written into dir/peg on first use), with a fresh request_id.
inline idl::JobRequest peg_load_request(const TempDir& dir, const client::Client& client) {
  if (!std::filesystem::exists(dir / "peg")) {
    EXPECT_EQ(run_tandem("example peg --out " + (dir / "peg").string()).code, 0);
  }
  client::SubmitOptions o;
  o.stages = "load";
  return client::make_request(dir / "peg", o, client.client_id());
}

}  // namespace tandem::test
