#pragma once
// Helpers of the integration tests that run a real tandemd: the daemon child process, per-test DDS domains, client
// settings. Every wait here is bounded so a failure cannot hang CI.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tandem/client/client.h"
#include "test_helpers.h"

namespace tandem::test {

using namespace std::chrono_literals;

inline constexpr auto kJobTimeout = 180s;  // a bound against hangs, not a speed target: CI shares 2 cores

/// A distinct domain per test process (ctest runs every test in its own process), away from the default 0;
/// $TANDEM_TEST_DOMAIN picks it instead (a developer's own range on a shared machine).
inline int test_domain() {
  if (const char* d = std::getenv("TANDEM_TEST_DOMAIN")) return std::atoi(d);
  return 20 + static_cast<int>(getpid() % 200);
}

/// One tandemd child process; killed with SIGKILL at destruction if still running. `extra_args` are appended to
/// its command line (e.g. --security DIR), `env` is set in its environment (e.g. the TANDEM_TEST_PAUSE_STAGE hook),
/// `binary` names the daemon executable in the build's bin folder.
class Daemon {
 public:
  Daemon(std::filesystem::path data_dir, int domain, int workers = 2, std::vector<std::string> extra_args = {},
         std::vector<std::pair<std::string, std::string>> env = {}, std::string binary = "tandemd")
      : data_dir_(std::move(data_dir)),
        domain_(domain),
        workers_(workers),
        extra_args_(std::move(extra_args)),
        env_(std::move(env)),
        binary_(std::move(binary)) {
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
    const std::string bin = std::string(TANDEM_BIN_DIR) + "/" + binary_;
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
  /// True while the daemon process has not exited (a crash shows here, not only as DDS timeouts).
  bool running() {
    int status = 0;
    if (pid_ > 0 && waitpid(pid_, &status, WNOHANG) == pid_) pid_ = -1;  // reaped: never signal that pid again
    return pid_ > 0;
  }
  int domain() const { return domain_; }
  const std::filesystem::path& data_dir() const { return data_dir_; }

 private:
  std::filesystem::path data_dir_;
  int domain_, workers_;
  std::vector<std::string> extra_args_;
  std::vector<std::pair<std::string, std::string>> env_;
  std::string binary_;
  pid_t pid_ = -1;
};

/// The last whitespace-separated word of `s` (the CLI prints job ids and state words last).
inline std::string last_word(const std::string& s) {
  const auto end = s.find_last_not_of(" \n");
  const auto begin = s.find_last_of(" \n", end);
  return s.substr(begin + 1, end - begin);
}

/// The document without what depends on the wall clock, on where the input folder was, or on whether a stage was
/// read back from its checkpoint after a restart.
inline nlohmann::json stable(nlohmann::json j) {
  if (j.is_object()) {
    for (const char* k : {"seconds", "load_timings", "assembly_dir", "timings", "resumed"}) j.erase(k);
    for (auto& [k, v] : j.items()) v = stable(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = stable(v);
  }
  return j;
}

/// Every artifact of two output folders: same file list, JSON equal on the stable fields, other files byte-equal.
inline void expect_same_artifacts(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::vector<std::string> fa, fb;
  for (const auto& e : std::filesystem::recursive_directory_iterator(a))
    if (e.is_regular_file()) fa.push_back(std::filesystem::relative(e.path(), a));
  for (const auto& e : std::filesystem::recursive_directory_iterator(b))
    if (e.is_regular_file()) fb.push_back(std::filesystem::relative(e.path(), b));
  std::sort(fa.begin(), fa.end());
  std::sort(fb.begin(), fb.end());
  ASSERT_EQ(fa, fb);
  for (const auto& f : fa) {
    if (std::filesystem::path(f).extension() == ".json") {
      EXPECT_EQ(stable(read_json(a / f)), stable(read_json(b / f))) << f;
    } else {
      std::ifstream ia(a / f, std::ios::binary), ib(b / f, std::ios::binary);
      EXPECT_EQ(std::string(std::istreambuf_iterator<char>(ia), {}),
                std::string(std::istreambuf_iterator<char>(ib), {}))
          << f;
    }
  }
}

/// Submits `assembly` through the CLI with --wait --out and checks it against an in-process `tandem plan`, both
/// with `options` (e.g. "--repair --stages load").
inline void expect_daemon_matches_plan(const std::filesystem::path& assembly, const std::string& seed,
                                       const std::string& options = "") {
  TempDir dir;
  Daemon d(dir / "data", test_domain());
  const CliRun plan =
      run_tandem("plan " + assembly.string() + " --out " + (dir / "plan").string() + " --seed " + seed + " " + options);
  ASSERT_EQ(plan.code, 0) << plan.output;
  const CliRun sub = run_tandem("submit " + assembly.string() + " --seed " + seed + " " + options + " --wait --out " +
                                (dir / "fetched").string() + " --domain " + std::to_string(d.domain()));
  ASSERT_EQ(sub.code, 0) << sub.output;
  EXPECT_THAT(sub.output, ::testing::HasSubstr("succeeded"));
  EXPECT_THAT(sub.output, ::testing::HasSubstr("fetched report.json"));
  expect_same_artifacts(dir / "plan", dir / "fetched");
  EXPECT_EQ(read_json(dir / "fetched" / "report.json")["status"], "succeeded");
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

/// Polls the job until `pred` holds (bounded); returns the last status seen.
inline client::JobInfo wait_until(client::Client& c, const std::string& job,
                                  const std::function<bool(const client::JobInfo&)>& pred,
                                  std::chrono::seconds timeout = kJobTimeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  client::JobInfo j = c.status(job, 10s);
  while (!pred(j) && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(20ms);
    j = c.status(job, 10s);
  }
  return j;
}

/// Waits until the job finishes (bounded), asserts it succeeded and fetches its artifacts into `out`; call it inside
/// ASSERT_NO_FATAL_FAILURE.
inline void fetch_succeeded(client::Client& c, const std::string& job, const std::filesystem::path& out) {
  const client::JobInfo done = wait_until(c, job, [](const client::JobInfo& j) { return j.terminal(); });
  ASSERT_EQ(done.state, idl::JobState::SUCCEEDED) << done.error;
  c.fetch(job, out);
}

/// Waits until the job is inside `stage` or has finished (bounded); returns its status then.
inline client::JobInfo wait_for_stage(client::Client& c, const std::string& job, const std::string& stage) {
  return wait_until(c, job, [&](const client::JobInfo& j) { return j.terminal() || j.stage == stage; });
}

/// Rows of stage_results per (job, stage), read straight from the store.
inline std::vector<std::pair<std::string, int>> stage_rows(const std::filesystem::path& db_file, const std::string& job) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(db_file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT stage, COUNT(*) FROM stage_results WHERE job_id = ?1 GROUP BY stage ORDER BY stage", -1,
                     &s, nullptr);
  sqlite3_bind_text(s, 1, job.c_str(), -1, SQLITE_TRANSIENT);
  std::vector<std::pair<std::string, int>> rows;
  while (sqlite3_step(s) == SQLITE_ROW)
    rows.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), sqlite3_column_int(s, 1));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return rows;
}

}  // namespace tandem::test
