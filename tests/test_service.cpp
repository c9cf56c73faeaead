// Integration tests of the service: a real tandemd process per test (fresh data dir, its own DDS domain), real
// DDS on SHM + UDP loopback, real SQLite. Every wait is bounded so a failure cannot hang CI.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "service_helpers.h"
#include "tandem/client/client.h"
#include "test_helpers.h"

using tandem::client::Client;
using tandem::client::JobInfo;
using tandem::idl::JobState;
using tandem::test::Daemon;
using tandem::test::expect_daemon_matches_plan;
using tandem::test::expect_same_artifacts;
using tandem::test::fetch_succeeded;
using tandem::test::kJobTimeout;
using tandem::test::last_word;
using tandem::test::peg_load_request;
using tandem::test::read_json;
using tandem::test::run_tandem;
using tandem::test::settings_for;
using tandem::test::stage_rows;
using tandem::test::TempDir;
using tandem::test::test_domain;
using tandem::test::wait_until;
using ::testing::HasSubstr;
using CliResult = tandem::test::CliRun;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

/// Submits the stool example in `dir/stool` with `seed` through `client`; returns the job id.
std::string submit_stool(Client& client, const TempDir& dir, std::uint64_t seed) {
  tandem::client::SubmitOptions o;
  o.seed = seed;
  o.stages = "sequence";  // the stool's board is wider than the printer bed: its fixture stage is infeasible
  return client.submit(tandem::client::make_request(dir / "stool", o, client.client_id())).job_id;
}

}  // namespace

TEST(Service, ExampleSubmittedMatchesInProcessPlan) {
  TempDir dir;
  ASSERT_EQ(run_tandem("example peg --out " + (dir / "peg").string()).code, 0);
  expect_daemon_matches_plan(dir / "peg", "5");
}

TEST(Service, BeamSubmittedMatchesInProcessPlan) {
  TANDEM_REQUIRE_ASSET(beam, "fabrica/beam");
  expect_daemon_matches_plan(beam, "7", "--stages fixture");  // the fixture STL travels over the artifact topic
}

TEST(Service, CliCommandsStatusListFetchAndLateSubscriber) {
  TempDir dir;
  Daemon d(dir / "data", test_domain());
  const std::string dom = " --domain " + std::to_string(d.domain());
  ASSERT_EQ(run_tandem("example bracket --out " + (dir / "bracket").string()).code, 0);
  const CliResult sub = run_tandem("submit " + (dir / "bracket").string() + " --stages load" + dom);
  ASSERT_EQ(sub.code, 0) << sub.output;
  const std::string job = last_word(sub.output);
  ASSERT_THAT(job, ::testing::StartsWith("j-"));
  const CliResult watch = run_tandem("watch " + job + dom);
  EXPECT_EQ(watch.code, 0) << watch.output;
  // A fresh process is a late subscriber: TRANSIENT_LOCAL gives it the current state.
  const CliResult status = run_tandem("status " + job + dom);
  EXPECT_EQ(status.code, 0) << status.output;
  EXPECT_EQ(last_word(status.output), "succeeded");
  const CliResult list = run_tandem("list" + dom);
  EXPECT_THAT(list.output, HasSubstr(job));
  const CliResult fetch = run_tandem("fetch " + job + " --out " + (dir / "f").string() + dom);
  EXPECT_EQ(fetch.code, 0) << fetch.output;
  EXPECT_EQ(read_json(dir / "f" / "report.json")["parts"].size(), 4u);
  // Failures: one line, non-zero.
  const CliResult unknown = run_tandem("status j-0000000000000000" + dom);
  EXPECT_NE(unknown.code, 0);
  EXPECT_THAT(unknown.output, HasSubstr("unknown job 'j-0000000000000000'"));
  const CliResult nodaemon = run_tandem("list --domain " + std::to_string((d.domain() + 100) % 230));
  EXPECT_NE(nodaemon.code, 0);
  EXPECT_THAT(nodaemon.output, HasSubstr("no tandemd"));
  for (const char* cmd : {"submit", "status", "watch", "cancel", "list", "fetch"}) {
    const CliResult help = run_tandem(std::string(cmd) + " --help");
    EXPECT_EQ(help.code, 0) << cmd;
    EXPECT_THAT(help.output, HasSubstr("--domain")) << cmd;
  }
}

TEST(Service, TenConcurrentJobsFromThreeClientsAllCompleteUnmixed) {
  TempDir dir;
  Daemon d(dir / "data", test_domain(), 3);
  const std::vector<std::string> examples{"peg", "bracket", "stool"};
  for (const auto& e : examples) ASSERT_EQ(run_tandem("example " + e + " --out " + (dir / e).string()).code, 0);
  struct Sent {
    std::string example;
    std::uint64_t seed;
    std::string job;
    JobInfo final;
    std::vector<std::string> parts;
  };
  std::vector<std::vector<Sent>> per_client(3);
  for (int i = 0; i < 10; ++i)
    per_client[i % 3].push_back({examples[i % 3], static_cast<std::uint64_t>(100 + i), "", {}, {}});
  std::vector<std::thread> threads;
  std::vector<std::string> errors(3);
  for (int c = 0; c < 3; ++c)
    threads.emplace_back([&, c] {
      try {
        Client client(settings_for(d));
        for (auto& s : per_client[c]) {
          tandem::client::SubmitOptions o;
          o.seed = s.seed;
          o.stages = "load";
          s.job = client.submit(tandem::client::make_request(dir / s.example, o, client.client_id())).job_id;
        }
        for (auto& s : per_client[c]) {
          s.final = client.watch(s.job, nullptr, kJobTimeout);
          if (s.final.state != JobState::SUCCEEDED) continue;
          client.fetch(s.job, dir / ("out-" + s.job));
        }
      } catch (const std::exception& e) {
        errors[c] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  std::set<std::string> jobs;
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(errors[c], "") << "client " << c;
    for (const auto& s : per_client[c]) {
      jobs.insert(s.job);
      EXPECT_EQ(s.final.state, JobState::SUCCEEDED) << s.job << ": " << s.final.error;
      const auto report = read_json(dir / ("out-" + s.job) / "report.json");
      EXPECT_EQ(report["seed"], s.seed) << s.job;
      std::set<std::string> got, want;
      for (const auto& p : report["parts"]) got.insert(p["id"]);
      for (const auto& e : fs::directory_iterator(dir / s.example))
        if (e.path().extension() != ".json") want.insert(e.path().stem());
      EXPECT_EQ(got, want) << s.job;
    }
  }
  EXPECT_EQ(jobs.size(), 10u);
}

// Issue 15's load case as a functional check: 20 clients (20 DDS participants) submit 5 jobs each at the same moment;
// every job completes once: 100 distinct jobs, all SUCCEEDED, 100 rows in the store, nothing lost or doubled.
// Latency under this load is measured by bench_service.
TEST(Service, TwentyClientsSubmittingAtOnceGetEveryJobDoneExactlyOnce) {
  TempDir dir;
  Daemon d(dir / "data", test_domain());
  ASSERT_EQ(run_tandem("example peg --out " + (dir / "peg").string()).code, 0);
  constexpr int kClients = 20, kJobsEach = 5;
  std::vector<std::vector<std::string>> jobs(kClients);
  std::vector<std::vector<JobInfo>> finals(kClients);
  std::vector<std::string> errors(kClients);
  std::mutex m;
  std::condition_variable cv;
  int ready = 0;
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c)
    threads.emplace_back([&, c] {
      try {
        // 21 participants starting at once on a loaded machine: discovery gets 30 s here because this test is
        // about no job lost or doubled; bench_service measures the latency. (Clients that never matched were the
        // profile's participant-id probe range, now 32: see tandem_dds_profiles.xml.)
        Client::Settings settings = settings_for(d);
        settings.discovery_timeout = 30s;
        Client client(settings);
        client.list(200ms);  // discovered the daemon before the start line
        std::vector<tandem::idl::JobRequest> requests;
        for (int k = 0; k < kJobsEach; ++k) requests.push_back(peg_load_request(dir, client));
        {
          std::unique_lock<std::mutex> lock(m);
          ++ready;
          cv.notify_all();
          cv.wait_for(lock, 60s, [&] { return ready == kClients; });
        }
        for (const auto& r : requests) jobs[c].push_back(client.submit(r).job_id);
        for (const auto& j : jobs[c]) finals[c].push_back(client.watch(j, nullptr, kJobTimeout));
      } catch (const std::exception& e) {
        errors[c] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  std::set<std::string> distinct;
  for (int c = 0; c < kClients; ++c) {
    EXPECT_EQ(errors[c], "") << "client " << c;
    for (const auto& j : finals[c]) EXPECT_EQ(j.state, JobState::SUCCEEDED) << j.job_id << ": " << j.error;
    distinct.insert(jobs[c].begin(), jobs[c].end());
  }
  EXPECT_EQ(distinct.size(), static_cast<std::size_t>(kClients * kJobsEach));
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2((dir / "data" / "jobs.db").c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  int rows = -1;
  sqlite3_exec(
      db, "SELECT COUNT(*) FROM jobs",
      [](void* n, int, char** v, char**) {
        *static_cast<int*>(n) = std::atoi(v[0]);
        return 0;
      },
      &rows, nullptr);
  sqlite3_close(db);
  EXPECT_EQ(rows, kClients * kJobsEach);
  EXPECT_EQ(Client(settings_for(d)).list().size(), static_cast<std::size_t>(kClients * kJobsEach));
}

TEST(Service, BadRequestsFailWithTheirReasonAndTheDaemonKeepsServing) {
  TempDir dir;
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  const auto good = [&] { return peg_load_request(dir, client); };
  const auto expect_failed = [&](tandem::idl::JobRequest r, const std::string& reason) {
    const JobInfo first = client.submit(r);
    const JobInfo j = first.terminal() ? first : client.watch(first.job_id, nullptr, kJobTimeout);
    EXPECT_EQ(j.state, JobState::FAILED) << reason;
    EXPECT_THAT(j.error, HasSubstr(reason));
  };
  {
    auto r = good();
    r.parts().clear();
    expect_failed(r, "request has no parts");
  }
  {
    auto r = good();
    r.parts()[0].data().assign(300, 'x');  // not an OBJ any more
    r.parts()[0].declared_size(300);
    expect_failed(r, r.parts()[0].name());  // the load stage names the part
  }
  {
    auto r = good();
    r.parts()[0].declared_size(2ull << 30);
    expect_failed(r, "declared size 2147483648 bytes exceeds the limit");
  }
  {
    auto r = good();
    const auto part = r.parts()[0];
    r.parts().clear();
    for (int i = 0; i < 10000; ++i) {
      auto p = part;
      p.name("p" + std::to_string(i));
      r.parts().push_back(p);
    }
    expect_failed(r, "request has 10000 parts, the limit is 64");
  }
  {
    auto r = good();
    r.workcell("robotron");
    expect_failed(r, "unknown workcell 'robotron'");
  }
  {
    auto r = good();
    r.unit("inch");
    expect_failed(r, "unknown unit 'inch', expected one of mm, cm, m");
  }
  {
    auto r = good();
    r.parts()[0].format("exe");
    expect_failed(r, "unsupported format 'exe'");
  }
  const JobInfo ok = client.watch(client.submit(good()).job_id, nullptr, kJobTimeout);
  EXPECT_EQ(ok.state, JobState::SUCCEEDED) << ok.error;
}

TEST(Service, SameRequestIdIsTheSameJob) {
  TempDir dir;
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  const auto r = peg_load_request(dir, client);
  const JobInfo a = client.submit(r);
  client.watch(a.job_id, nullptr, kJobTimeout);
  const JobInfo b = client.submit(r);
  EXPECT_EQ(a.job_id, b.job_id);
  EXPECT_EQ(client.list().size(), 1u);
}

// kill -9 while the job is inside a given stage, restart: the job completes, with the same artifacts as an
// uninterrupted in-process run, and no stage result stored twice. One case per pipeline stage after loading. The
// sequence stage takes milliseconds on the stool, so there the first daemon pauses on entering it (the
// TANDEM_TEST_PAUSE_STAGE hook) to be killed inside it; the restarted daemon runs without the hook.
class KillDuringStage : public ::testing::TestWithParam<std::string> {};

TEST_P(KillDuringStage, RestartCompletesWithTheSameResult) {
  const std::string stage = GetParam();
  TempDir dir;
  ASSERT_EQ(run_tandem("example stool --out " + (dir / "stool").string()).code, 0);
  const CliResult plan = run_tandem("plan " + (dir / "stool").string() + " --out " + (dir / "plan").string() +
                                    " --seed 11 --stages sequence");
  ASSERT_EQ(plan.code, 0) << plan.output;
  std::string job;
  {
    std::vector<std::pair<std::string, std::string>> env;
    if (stage == "sequence") env.emplace_back("TANDEM_TEST_PAUSE_STAGE", "sequence:60");
    Daemon d(dir / "data", test_domain(), 2, {}, env);
    Client client(settings_for(d));
    job = submit_stool(client, dir, 11);
    const JobInfo running = wait_until(client, job, [&](const JobInfo& j) {
      return j.terminal() || (j.state == JobState::RUNNING && j.stage == stage);
    });
    ASSERT_EQ(running.state, JobState::RUNNING) << "the job finished before it could be killed: " << running.error;
    ASSERT_EQ(running.stage, stage);
    d.kill9();
  }
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  ASSERT_NO_FATAL_FAILURE(fetch_succeeded(client, job, dir / "fetched"));
  expect_same_artifacts(dir / "plan", dir / "fetched");
  const auto rows = stage_rows(dir / "data" / "jobs.db", job);
  for (const auto& [name, n] : rows) EXPECT_EQ(n, 1) << name;
  EXPECT_TRUE(std::any_of(rows.begin(), rows.end(), [&](const auto& r) { return r.first == stage; }))
      << "the interrupted stage was run again and stored once";
  // Stages finished before the kill are read back from their checkpoints; the interrupted one runs again.
  const std::vector<std::string> order{"load", "precedence", "grasps", "sequence"};
  const auto killed_at = std::find(order.begin(), order.end(), stage) - order.begin();
  const auto report = read_json(dir / "fetched" / "report.json");
  for (const auto& s : report["stages"]) {
    const auto k = std::find(order.begin(), order.end(), s["name"].get<std::string>()) - order.begin();
    EXPECT_EQ(s.value("resumed", false), k > 0 && k < killed_at) << s["name"];
  }
}

INSTANTIATE_TEST_SUITE_P(Service, KillDuringStage, ::testing::Values("precedence", "grasps", "sequence"),
                         [](const auto& info) { return info.param; });

TEST(Service, CancelDuringTheLongestStage) {
  TempDir dir;
  ASSERT_EQ(run_tandem("example stool --out " + (dir / "stool").string()).code, 0);
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  const std::string job = submit_stool(client, dir, 0);
  const JobInfo running = wait_until(client, job, [](const JobInfo& j) {
    return j.terminal() || (j.state == JobState::RUNNING && j.stage == "grasps");
  });
  ASSERT_EQ(running.state, JobState::RUNNING);
  std::this_thread::sleep_for(500ms);  // well inside the stage's candidate checks, not at its first progress sample
  const auto t0 = std::chrono::steady_clock::now();
  const JobInfo cancelled = client.cancel(job);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(cancelled.state, JobState::CANCELLED);
  EXPECT_LE(seconds, 5.0);  // the contract is 1 s; measured precisely in bench_service
  // The daemon keeps serving, and the cancelled state is what a late subscriber sees.
  Client late(settings_for(d));
  EXPECT_EQ(late.status(job).state, JobState::CANCELLED);
  const CliResult fetch =
      run_tandem("fetch " + job + " --out " + (dir / "f").string() + " --domain " + std::to_string(d.domain()));
  EXPECT_NE(fetch.code, 0);
  EXPECT_THAT(fetch.output, HasSubstr("has no artifacts"));
}

// The crash-test hook must not wedge the daemon: a job paused inside a stage still cancels at once, and the
// daemon keeps answering.
TEST(Service, CancelInterruptsTheTestPauseHook) {
  TempDir dir;
  ASSERT_EQ(run_tandem("example peg --out " + (dir / "peg").string()).code, 0);
  Daemon d(dir / "data", test_domain(), 2, {}, {{"TANDEM_TEST_PAUSE_STAGE", "precedence:60"}});
  Client client(settings_for(d));
  const std::string job = client.submit(tandem::client::make_request(dir / "peg", {}, client.client_id())).job_id;
  const JobInfo paused = tandem::test::wait_for_stage(client, job, "precedence");
  ASSERT_EQ(paused.state, JobState::RUNNING);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(client.cancel(job).state, JobState::CANCELLED);
  EXPECT_LE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_EQ(Client(settings_for(d)).status(job).state, JobState::CANCELLED);
}

TEST(Service, SigtermExitsZeroAndTheJobResumesOnRestart) {
  TempDir dir;
  ASSERT_EQ(run_tandem("example stool --out " + (dir / "stool").string()).code, 0);
  std::string job;
  {
    Daemon d(dir / "data", test_domain());
    Client client(settings_for(d));
    job = submit_stool(client, dir, 0);
    wait_until(client, job, [](const JobInfo& j) { return j.terminal() || j.stage == "precedence"; });
    EXPECT_EQ(d.terminate(), 0);
  }
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  EXPECT_EQ(wait_until(client, job, [](const JobInfo& j) { return j.terminal(); }).state, JobState::SUCCEEDED);
}

TEST(Service, CrashAfterACompletedStageResumesFromItsCheckpoint) {
  TempDir dir;
  ASSERT_EQ(run_tandem("example stool --out " + (dir / "stool").string()).code, 0);
  std::string job;
  {
    Daemon d(dir / "data", test_domain());
    Client client(settings_for(d));
    job = submit_stool(client, dir, 5);
    ASSERT_NO_FATAL_FAILURE(fetch_succeeded(client, job, dir / "first"));
    d.kill9();
  }
  // Put the store and the job folder in the state a kill -9 leaves between the commit of the last stage checkpoint
  // and the final commit: the job still RUNNING, no artifacts recorded, out/ gone.
  const fs::path db_file = dir / "data" / "jobs.db";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_file.c_str(), &db), SQLITE_OK);
    const std::string sql = "UPDATE jobs SET state = " + std::to_string(static_cast<int>(JobState::RUNNING)) +
                            " WHERE job_id = '" + job + "'; DELETE FROM artifacts WHERE job_id = '" + job + "';" +
                            "SELECT COUNT(*) FROM stage_results WHERE job_id = '" + job +
                            "' AND stage = 'precedence' AND output LIKE '%tandem.precedence/1%';";
    int checkpoints = -1;
    char* err = nullptr;
    sqlite3_exec(
        db, sql.c_str(),
        [](void* n, int, char** v, char**) {
          *static_cast<int*>(n) = std::atoi(v[0]);
          return 0;
        },
        &checkpoints, &err);
    ASSERT_EQ(err, nullptr) << err;
    sqlite3_close(db);
    EXPECT_EQ(checkpoints, 1) << "the precedence checkpoint is committed when the stage finishes";
  }
  fs::remove_all(dir / "data" / "jobs" / job / "out");
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  ASSERT_NO_FATAL_FAILURE(fetch_succeeded(client, job, dir / "second"));
  const auto report = read_json(dir / "second" / "report.json");
  ASSERT_EQ(report["stages"].size(), 4u);
  EXPECT_EQ(report["stages"][0].value("resumed", false), false) << "loading is always redone";
  EXPECT_EQ(report["stages"][1]["name"], "precedence");
  EXPECT_EQ(report["stages"][2]["name"], "grasps");
  EXPECT_EQ(report["stages"][3]["name"], "sequence");
  for (int k : {1, 2, 3})
    EXPECT_EQ(report["stages"][k].value("resumed", false), true) << "resumed from the checkpoint, not recomputed";
  EXPECT_EQ(report["objective"], read_json(dir / "first" / "report.json")["objective"]);
  for (const char* f : {"precedence.json", "precedence.dot", "grasps.json", "sequence.json"}) {
    std::ifstream a(dir / "first" / f, std::ios::binary), b(dir / "second" / f, std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}), std::string(std::istreambuf_iterator<char>(b), {}))
        << f;
  }
  for (const auto& [stage, n] : stage_rows(db_file, job)) EXPECT_EQ(n, 1) << stage;
}

TEST(Service, OneLongLivedClientFetchesAndCancelsMoreThanTenTimes) {
  // Fetch requests and cancels are keyed samples: a writer with Fast DDS's default of 10 instances refused the
  // 11th, and a long-lived client (an MES integration) stalled.
  TempDir dir;
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  const std::string job = client.submit(peg_load_request(dir, client)).job_id;
  ASSERT_EQ(wait_until(client, job, [](const JobInfo& j) { return j.terminal(); }).state, JobState::SUCCEEDED);
  for (int i = 0; i < 12; ++i) {
    const auto files = client.fetch(job, dir / ("fetch" + std::to_string(i)));
    EXPECT_FALSE(files.empty()) << "fetch " << i;
  }
  for (int i = 0; i < 12; ++i) {
    const std::string other = client.submit(peg_load_request(dir, client)).job_id;
    const JobInfo after = client.cancel(other);
    EXPECT_TRUE(after.state == JobState::CANCELLED || after.state == JobState::SUCCEEDED) << "cancel " << i;
  }
}

// train_insertion (stage_options.insertion): the job trains an assembly specialist, reports it on the progress topic,
// keeps its checkpoint across a kill -9 and resumes there, and ships the trained policy; a second training job
// cancels.
TEST(Service, TrainInsertionResumesAfterAKillAndShipsTheSpecialist) {
  TempDir dir;
  ASSERT_EQ(run_tandem("example peg --out " + (dir / "peg").string()).code, 0);
  tandem::client::SubmitOptions o;
  o.seed = 4;
  // 16 environments, 32 epochs of 16 × 32 env-steps, a checkpoint after every epoch (mid-episode: 127 actions each).
  o.stage_options = {
      {"insertion", {{"train_insertion", 32 * 512}, {"envs", 16}, {"trials", 32}, {"checkpoint_seconds", 0}}}};
  o.stages = "insertion";
  std::string job;
  const fs::path checkpoint = dir / "data" / "jobs";
  {
    Daemon d(dir / "data", test_domain());
    Client client(settings_for(d));
    job = client.submit(tandem::client::make_request(dir / "peg", o, client.client_id())).job_id;
    const fs::path file = checkpoint / job / "work" / "insertion" / "checkpoint.pt";
    bool training_seen = false;
    const JobInfo at_checkpoint = wait_until(client, job, [&](const JobInfo& j) {
      training_seen = training_seen || j.message.find("training a specialist") != std::string::npos;
      return j.terminal() || fs::exists(file);
    });
    ASSERT_FALSE(at_checkpoint.terminal()) << at_checkpoint.error;
    EXPECT_TRUE(training_seen || at_checkpoint.stage == "insertion") << at_checkpoint.message;
    d.kill9();
  }
  Daemon d(dir / "data", test_domain());
  Client client(settings_for(d));
  ASSERT_NO_FATAL_FAILURE(fetch_succeeded(client, job, dir / "fetched"));
  const nlohmann::json doc = read_json(dir / "fetched" / "insertion.json");
  EXPECT_EQ(doc.at("policy").at("trained_for_job"), true);
  EXPECT_GT(doc.at("policy").at("resumed_from_steps").get<std::uint64_t>(), 0u)
      << "the restarted daemon went on from the checkpoint instead of training again";
  ASSERT_EQ(doc.at("evaluations").size(), 2u);
  EXPECT_EQ(doc.at("evaluations")[1].at("policy"), "specialist");
  EXPECT_EQ(doc.at("evaluations")[1].at("trials"), 32);
  const nlohmann::json info = read_json(dir / "fetched" / "policy" / "policy.json");
  EXPECT_EQ(info.at("provenance").at("steps"), 32 * 512);
  EXPECT_TRUE(fs::file_size(dir / "fetched" / "policy" / "policy.pt") > 0);

  // A misspelt option fails the job naming it; the daemon goes on serving.
  tandem::client::SubmitOptions bad = o;
  bad.stage_options = {{"insertion", {{"train_insertoin", 10}}}};
  const std::string bad_job = client.submit(tandem::client::make_request(dir / "peg", bad, client.client_id())).job_id;
  const JobInfo failed = wait_until(client, bad_job, [](const JobInfo& j) { return j.terminal(); });
  EXPECT_EQ(failed.state, JobState::FAILED);
  EXPECT_THAT(failed.error, HasSubstr("unknown option 'train_insertoin'"));

  // Cancelled while it trains, the job ends CANCELLED.
  tandem::client::SubmitOptions longer = o;
  longer.seed = 5;
  longer.stage_options["insertion"]["train_insertion"] = 10000 * 512;
  const std::string long_job =
      client.submit(tandem::client::make_request(dir / "peg", longer, client.client_id())).job_id;
  const JobInfo training = wait_until(client, long_job, [](const JobInfo& j) {
    return j.terminal() || j.message.find("training a specialist") != std::string::npos;
  });
  ASSERT_FALSE(training.terminal()) << training.error;
  const auto t0 = std::chrono::steady_clock::now();
  client.cancel(long_job);
  const JobInfo cancelled = wait_until(client, long_job, [](const JobInfo& j) { return j.terminal(); });
  EXPECT_EQ(cancelled.state, JobState::CANCELLED);
  // Measured, not bounded (the target is 1 s): the training stops between env-steps or minibatches.
  std::cout << "cancel to CANCELLED while training: "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";
}
