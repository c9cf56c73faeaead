// Service benchmark (issues 6 and 15): status latency (daemon stamp -> client watch callback), artifact fetch time
// over SHM and over UDP loopback, jobs per minute for small jobs, 20 clients at once, a soak of small jobs, the
// daemon's resident memory, and the first-status delay at a Cyclone DDS client (examples/mes_client).
// Usage: build/bin/bench_service [--repeat N] [--workers K] [--jobs N] [--latency-jobs N] [--plate-mm L]
//                                [--load-clients N] [--load-jobs N] [--soak-jobs N] [--foreign-runs N]
//                                [--domain D] [--keep]
// It starts tandemd itself (from its own folder) on a temporary data dir and a DDS domain of its own, and always
// kills it at the end: by the destructor, by a signal handler, and by PR_SET_PDEATHSIG if this process dies hard.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "tandem/client/client.h"
#include "tandem/fixture/export.h"
#include "tandem/idl/dds.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/planner/clock.h"

namespace fs = std::filesystem;
using tandem::client::Client;
using tandem::client::JobInfo;
using tandem::planner::seconds_since;
using SteadyClock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

/// The daemon child, visible to the signal handler so Ctrl-C of the benchmark never leaves a tandemd behind.
std::atomic<pid_t> g_child{-1};

extern "C" void on_stop_signal(int sig) {
  const pid_t pid = g_child.load();
  if (pid > 0) ::kill(pid, SIGKILL);  // async-signal-safe, unlike everything a destructor would do
  _exit(128 + sig);
}

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

/// One tandemd child process: stdout and stderr go to `log`; SIGKILLed at destruction if still running.
class DaemonProcess {
 public:
  DaemonProcess(const fs::path& bin, const std::vector<std::string>& args, const fs::path& log) {
    // Everything the child needs is built before fork: the client's DDS threads may exist already, so the child may
    // only call async-signal-safe functions until exec.
    std::vector<std::string> all{bin.string()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string log_file = log.string();
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // the benchmark dying (even by SIGKILL) takes the daemon with it
      if (getppid() != parent) _exit(127);  // it died before prctl took effect
      const int fd = open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
    g_child = pid_;
  }
  ~DaemonProcess() { kill9(); }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Throws when the daemon has exited (e.g. a bad option), so a dead daemon reads as such, not as a DDS timeout.
  void require_running(const fs::path& log) {
    int status = 0;
    if (pid_ > 0 && waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      g_child = -1;
      std::ifstream in(log);
      std::stringstream s;
      s << in.rdbuf();
      throw std::runtime_error("tandemd exited early (status " + std::to_string(status) + "); its log:\n" + s.str());
    }
  }
  void kill9() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    g_child = -1;
  }
  /// SIGTERM (the daemon's drain path), then its exit code; -1 and SIGKILL if it takes over 30 s.
  int terminate() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    const auto end = SteadyClock::now() + 30s;
    while (SteadyClock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        g_child = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(50ms);
    }
    kill9();
    return -1;
  }

 private:
  pid_t pid_ = -1;
};

/// VmRSS, its parts and VmHWM of a process in MiB (the kernel reports kB = KiB). The parts tell heap growth (anon)
/// from mapped libraries (file) and the Fast DDS shared-memory segments the process touched (shmem).
struct Memory {
  double rss_mib = 0, anon_mib = 0, file_mib = 0, shmem_mib = 0, hwm_mib = 0;
  std::string text() const {
    char b[160];
    std::snprintf(b, sizeof b, "%.1f MiB (anon %.1f, file %.1f, shmem %.1f)", rss_mib, anon_mib, file_mib, shmem_mib);
    return b;
  }
};

Memory memory_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  if (!in) throw std::runtime_error("/proc/" + std::to_string(pid) + "/status: cannot read (daemon gone?)");
  Memory m;
  std::string line;
  while (std::getline(in, line)) {
    double kb = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %lf kB", &kb) == 1) m.rss_mib = kb / 1024.0;
    if (std::sscanf(line.c_str(), "VmHWM: %lf kB", &kb) == 1) m.hwm_mib = kb / 1024.0;
    if (std::sscanf(line.c_str(), "RssAnon: %lf kB", &kb) == 1) m.anon_mib = kb / 1024.0;
    if (std::sscanf(line.c_str(), "RssFile: %lf kB", &kb) == 1) m.file_mib = kb / 1024.0;
    if (std::sscanf(line.c_str(), "RssShmem: %lf kB", &kb) == 1) m.shmem_mib = kb / 1024.0;
  }
  return m;
}

/// Nearest-rank percentile (p in (0, 1]) of a non-empty sample.
double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
  return v[std::min(v.size(), std::max<std::size_t>(rank, 1)) - 1];
}

/// Two square plates of side `side_mm`, 5 mm thick, one on the other, as binary STL (millimetres). The precedence
/// stage writes one contact point per mm² of the top plate's face that touches the base (README "precedence.json"),
/// so `side_mm` sets the size of precedence.json: the largest artifact any implemented stage produces.
void write_plates(const fs::path& dir, double side_mm) {
  using tandem::planner::Box;
  const double s = side_mm / 1000.0, t = 0.005;
  fs::create_directories(dir);
  const auto base = tandem::planner::rectilinear_solid({Box{{0, 0, 0}, {s, s, t}}});
  const auto top = tandem::planner::rectilinear_solid({Box{{0, 0, t}, {s, s, 2 * t}}});
  tandem::fixture::export_mesh(base, dir / "base.stl", tandem::fixture::MeshFormat::StlBinary);
  tandem::fixture::export_mesh(top, dir / "top.stl", tandem::fixture::MeshFormat::StlBinary);
  std::ofstream(dir / "assembly.json") << R"({ "unit": "mm", "base_part": "base" })" << "\n";
}

/// Submits a request and returns its job id; a refusal is an error (the benchmark's inputs are all valid).
std::string submit(Client& c, const tandem::idl::JobRequest& request) {
  const JobInfo j = c.submit(request);
  if (j.state == tandem::idl::JobState::FAILED)
    throw std::runtime_error("job refused: " + j.error);
  return j.job_id;
}

JobInfo wait_done(Client& c, const std::string& job) {
  const JobInfo j = c.watch(job, nullptr, 300s);
  if (j.state != tandem::idl::JobState::SUCCEEDED)
    throw std::runtime_error("job " + job + " ended " + j.state_word() + ": " + j.error);
  return j;
}

/// Status latency samples: every live sample the watch callback gets, and the stage / state changes among them.
struct Latency {
  std::vector<double> all_ms, change_ms;
};

/// Submits `n` jobs one after another and watches each; the latency of a sample is the callback's wall clock minus
/// the daemon's stamp_ns (one machine, one clock). The first callback of a watch is skipped: it is the retained
/// current status, received before watch was called, so its age is not a delivery latency.
Latency measure_latency(Client& c, const tandem::client::SubmitOptions& options, const fs::path& assembly, int n) {
  Latency l;
  for (int i = 0; i < n; ++i) {
    const std::string job = submit(c, tandem::client::make_request(assembly, options, c.client_id()));
    bool first = true;
    std::string last_key;
    const JobInfo done = c.watch(
        job,
        [&](const JobInfo& s) {
          const double ms = (static_cast<double>(wall_ns()) - static_cast<double>(s.stamp_ns)) / 1e6;
          const std::string key = s.state_word() + "/" + s.stage;
          if (!first) {
            l.all_ms.push_back(ms);
            if (key != last_key) l.change_ms.push_back(ms);
          }
          first = false;
          last_key = key;
        },
        300s);
    if (done.state != tandem::idl::JobState::SUCCEEDED)
      throw std::runtime_error("latency job " + job + " ended " + done.state_word() + ": " + done.error);
  }
  return l;
}

/// Fetch timings of one job, `repeat` fresh client connections with two fetches each.
struct FetchTimes {
  std::vector<double> first_s;  ///< a connection's first fetch: its artifact endpoints are created and matched in it
  std::vector<double> warm_s;   ///< its second fetch: endpoints already matched, the transfer itself
  int failed = 0;               ///< fetches that did not complete within kFetchTimeout
  std::string failure;          ///< the first failure's message
  std::vector<tandem::client::FetchedFile> files;
};

/// 10x the 1 s target: a fetch that has not finished by then has stalled, and counting it beats waiting the
/// library's default 60 s for each.
constexpr auto kFetchTimeout = 10s;

/// A fresh Client per pair of fetches, and not one Client for all: a Client stops fetching after its 10th fetch
/// (the fetch writer's default max_instances of 10 with a new fetch_id key per fetch, see the report), and the
/// `tandem fetch` command line is one connection per fetch anyway.
FetchTimes measure_fetch(const Client::Settings& settings, const std::string& job, const fs::path& out, int repeat) {
  FetchTimes t;
  for (int k = 0; k < repeat; ++k) {
    Client c(settings);
    c.list(200ms);  // discovered the daemon: what is timed below is the fetch, not the participant discovery
    for (auto* times : {&t.first_s, &t.warm_s}) {
      const auto t0 = SteadyClock::now();
      try {
        t.files = c.fetch(job, out, kFetchTimeout);
        times->push_back(seconds_since(t0));
      } catch (const tandem::client::ClientError& e) {
        if (!t.failed++) t.failure = e.what();
        std::fprintf(stderr, "bench_service: connection %d: %s\n", k + 1, e.what());
      }
    }
  }
  if (t.warm_s.empty() || t.first_s.empty())
    throw std::runtime_error("no fetch of job " + job + " completed: " + t.failure);
  return t;
}

/// Issue 15's load case: `clients` clients (one DDS participant each) submit `each` peg load jobs at the same moment
/// and watch all of them; the latency of every live status sample, and what came back.
struct LoadRun {
  int submitted = 0, succeeded = 0, distinct = 0, listed = 0;  ///< listed: jobs of these requests a fresh client sees
  double seconds = 0;                                          ///< from the start line to the last job's end
  std::vector<double> latency_ms;
  std::string error;  ///< the first client's failure
};

LoadRun measure_load(const Client::Settings& settings, const fs::path& peg, int clients, int each) {
  LoadRun run;
  std::mutex m;
  std::condition_variable cv;
  int ready = 0;
  SteadyClock::time_point start;
  std::set<std::string> request_ids, job_ids;
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&] {
      try {
        Client client(settings);
        client.list(200ms);  // discovered before the start line: what is timed is the load, not discovery
        tandem::client::SubmitOptions o;
        o.stages = "load";
        std::vector<tandem::idl::JobRequest> requests;
        for (int k = 0; k < each; ++k) requests.push_back(tandem::client::make_request(peg, o, client.client_id()));
        {
          std::unique_lock<std::mutex> lock(m);
          for (const auto& r : requests) request_ids.insert(r.request_id());
          if (++ready == clients) start = SteadyClock::now();
          cv.notify_all();
          cv.wait(lock, [&] { return ready == clients; });
        }
        std::vector<std::string> jobs;
        for (const auto& r : requests) jobs.push_back(submit(client, r));
        // One watcher per job, so every job's live samples are seen, not only those of the job watched first.
        std::vector<std::thread> watchers;
        for (const auto& job : jobs)
          watchers.emplace_back([&, job] {
            bool first = true;
            std::vector<double> mine;
            const JobInfo done = client.watch(
                job,
                [&](const JobInfo& s) {
                  if (!first) mine.push_back((static_cast<double>(wall_ns()) - static_cast<double>(s.stamp_ns)) / 1e6);
                  first = false;  // the retained current status, received before watch: not a delivery
                },
                300s);
            std::lock_guard<std::mutex> lock(m);
            run.latency_ms.insert(run.latency_ms.end(), mine.begin(), mine.end());
            ++run.submitted;
            job_ids.insert(job);
            if (done.state == tandem::idl::JobState::SUCCEEDED) ++run.succeeded;
          });
        for (auto& w : watchers) w.join();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(m);
        if (run.error.empty()) run.error = e.what();
      }
    });
  for (auto& t : threads) t.join();
  run.seconds = seconds_since(start);
  run.distinct = static_cast<int>(job_ids.size());
  for (const JobInfo& j : Client(settings).list())
    if (request_ids.count(j.request_id)) ++run.listed;
  return run;
}

/// First-status delays of the Cyclone DDS client (examples/mes_client), one fresh process per run, each submitting
/// the peg through `--stages load`: the delay it prints from its request to the daemon's first status.
struct ForeignRuns {
  std::vector<double> first_ms;
  int failed = 0;
  std::string failure;
};

/// `runs` rounds, each one run against every domain in turn, so a changing machine load affects them alike.
std::vector<ForeignRuns> measure_foreign_client(const fs::path& mes_client, const std::vector<int>& domains,
                                                const fs::path& peg, int runs) {
  std::vector<ForeignRuns> all(domains.size());
  for (int k = 0; k < runs; ++k)
    for (std::size_t d = 0; d < domains.size(); ++d) {
      const std::string cmd = mes_client.string() + " --domain " + std::to_string(domains[d]) +
                              " --timeout 60 submit " + peg.string() + " --stages load 2>&1";
      FILE* pipe = popen(cmd.c_str(), "r");
      std::string out;
      char buf[4096];
      while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
      const int status = pclose(pipe);
      const auto at = out.find("first status ");
      const double ms = at == std::string::npos ? -1 : std::atof(out.c_str() + at + 13);
      ForeignRuns& r = all[d];
      if (status != 0 || ms < 0) {
        if (!r.failed++) r.failure = out.substr(0, 300);
        continue;
      }
      r.first_ms.push_back(ms);
    }
  return all;
}

/// Waits until a fresh client connection sees the daemon (its request reader, created last, is matched).
double wait_daemon(Client& c, DaemonProcess& d, const fs::path& log, SteadyClock::time_point started) {
  c.list(200ms);  // throws "no tandemd found" after the discovery timeout
  d.require_running(log);
  return seconds_since(started);
}

int arg_int(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], name)) return std::atoi(argv[i + 1]);
  return fallback;
}

bool has_flag(int argc, char** argv, const char* name) {
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], name)) return true;
  return false;
}

const char* verdict(bool ok) { return ok ? "yes" : "**no**"; }

int run(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {10, 2});
  const int jobs = std::max(1, arg_int(argc, argv, "--jobs", 60));
  const int latency_jobs = std::max(1, arg_int(argc, argv, "--latency-jobs", 20));
  const int plate_mm = arg_int(argc, argv, "--plate-mm", 292);
  // Away from the tests' 20..219 (test_service.cpp) so a benchmark beside a ctest run never sees its daemons.
  // Three daemons use domain .. domain + 2, and tandemd takes domains up to 232.
  const int domain = arg_int(argc, argv, "--domain", 220 + static_cast<int>(getpid() % 11));
  if (domain < 0 || domain + 2 > 232) {
    std::fprintf(stderr, "bench_service: --domain must be in 0..230 (its daemons use D, D+1 and D+2), got %d\n", domain);
    return 2;
  }
  const bool keep = has_flag(argc, argv, "--keep");
  const int load_clients = std::max(1, arg_int(argc, argv, "--load-clients", 20));
  const int load_each = std::max(1, arg_int(argc, argv, "--load-jobs", 5));
  const int soak_jobs = std::max(1, arg_int(argc, argv, "--soak-jobs", 300));
  const int foreign_runs = std::max(1, arg_int(argc, argv, "--foreign-runs", 20));

  const fs::path self(argv[0]);
  const fs::path bin_dir = self.has_parent_path() ? self.parent_path() : fs::read_symlink("/proc/self/exe").parent_path();
  const fs::path tandemd = bin_dir / "tandemd";
  if (!fs::exists(tandemd)) throw std::runtime_error(tandemd.string() + ": not found (build the tandemd target)");

  char tmpl[] = "/tmp/bench_service.XXXXXX";
  if (!mkdtemp(tmpl)) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  const fs::path tmp(tmpl), data = tmp / "data", log = tmp / "tandemd.log";
  struct Cleanup {
    fs::path dir;
    bool keep;
    ~Cleanup() {
      // On an error the folder (with tandemd.log) is the evidence: keep it.
      if (keep || std::uncaught_exceptions() > 0) std::fprintf(stderr, "bench_service: kept %s\n", dir.c_str());
      else fs::remove_all(dir);
    }
  } cleanup{tmp, keep};

  tandem::fixture::write_example(tandem::planner::make_example("peg"), tmp / "peg");
  tandem::fixture::write_example(tandem::planner::make_example("stool"), tmp / "stool");
  write_plates(tmp / "plates", plate_mm);

  const std::vector<std::string> common{"--data-dir", data.string(), "--domain", std::to_string(domain), "--workers",
                                        std::to_string(workers)};
  std::fprintf(stderr, "bench_service: tandemd %s, domain %d, data %s\n", tandemd.c_str(), domain, data.c_str());

  // ---- Daemon 1: the default profile (SHM for data, UDP loopback for discovery). ----
  auto started = SteadyClock::now();
  auto daemon = std::make_unique<DaemonProcess>(tandemd, common, log);
  Client::Settings shm_settings;
  shm_settings.domain = domain;
  auto client = std::make_unique<Client>(shm_settings);
  const double startup_s = wait_daemon(*client, *daemon, log, started);
  std::this_thread::sleep_for(2s);  // let start-up allocations (DDS pools, SQLite cache) settle before reading RSS
  const Memory mem_start = memory_of(daemon->pid());

  // Status latency on jobs with several stage changes and progress samples: the stool through precedence.
  tandem::client::SubmitOptions stool_options;
  stool_options.stages = "precedence";
  const Latency lat = measure_latency(*client, stool_options, tmp / "stool", latency_jobs);
  std::this_thread::sleep_for(2s);
  const Memory mem_latency = memory_of(daemon->pid());

  // Jobs per minute: small load-only jobs (the peg), all submitted back to back, then one at a time.
  tandem::client::SubmitOptions peg_options;
  peg_options.stages = "load";
  std::vector<tandem::idl::JobRequest> requests;
  for (int i = 0; i < jobs; ++i) requests.push_back(tandem::client::make_request(tmp / "peg", peg_options, client->client_id()));
  auto t0 = SteadyClock::now();
  std::vector<std::string> ids;
  for (const auto& r : requests) ids.push_back(submit(*client, r));
  for (const auto& id : ids) wait_done(*client, id);
  const double batch_s = seconds_since(t0);
  const int serial_jobs = std::max(1, jobs / 3);
  t0 = SteadyClock::now();
  for (int i = 0; i < serial_jobs; ++i)
    wait_done(*client, submit(*client, tandem::client::make_request(tmp / "peg", peg_options, client->client_id())));
  const double serial_s = seconds_since(t0);
  std::this_thread::sleep_for(2s);  // idle again: no job running, workers parked
  const Memory mem_jobs = memory_of(daemon->pid());

  // Cancel latency: from the cancel request to the CANCELLED status, 1 s into the longest stage (grasps).
  std::vector<double> cancel_ms;
  int cancel_missed = 0;
  tandem::client::SubmitOptions grasp_options;
  grasp_options.stages = "grasps";
  for (int k = 0; k < 5; ++k) {
    const std::string id = submit(*client, tandem::client::make_request(tmp / "stool", grasp_options, client->client_id()));
    JobInfo j = client->status(id);
    const auto give_up = SteadyClock::now() + 60s;
    while (!j.terminal() && !(j.state == tandem::idl::JobState::RUNNING && j.stage == "grasps") &&
           SteadyClock::now() < give_up) {
      std::this_thread::sleep_for(5ms);
      j = client->status(id);
    }
    std::this_thread::sleep_for(1s);
    const auto c0 = SteadyClock::now();
    const JobInfo after = client->cancel(id);
    if (after.state == tandem::idl::JobState::CANCELLED)
      cancel_ms.push_back(seconds_since(c0) * 1e3);
    else
      ++cancel_missed;  // it finished before the cancel arrived
  }

  // The large artifact: the plates through precedence.
  tandem::client::SubmitOptions plate_options;
  plate_options.stages = "precedence";
  t0 = SteadyClock::now();
  const std::string big = submit(*client, tandem::client::make_request(tmp / "plates", plate_options, client->client_id()));
  wait_done(*client, big);
  const double big_job_s = seconds_since(t0);
  const FetchTimes shm = measure_fetch(shm_settings, big, tmp / "fetched-shm", repeat);
  // A real fixture: the peg through the fixture stage, its STL fetched as a print station would.
  tandem::client::SubmitOptions fixture_options;
  fixture_options.stages = "fixture";
  t0 = SteadyClock::now();
  const std::string fixture_job =
      submit(*client, tandem::client::make_request(tmp / "peg", fixture_options, client->client_id()));
  wait_done(*client, fixture_job);
  const double fixture_job_s = seconds_since(t0);
  const FetchTimes fixture_fetch = measure_fetch(shm_settings, fixture_job, tmp / "fetched-fixture", repeat);
  std::this_thread::sleep_for(2s);
  const Memory mem_fetch = memory_of(daemon->pid());
  // Load: many clients at once (issue 15), and the idle RSS after them.
  const LoadRun crowd = measure_load(shm_settings, tmp / "peg", load_clients, load_each);
  std::this_thread::sleep_for(2s);
  const Memory mem_crowd = memory_of(daemon->pid());

  // A client on another DDS implementation: the Cyclone DDS example client, over UDP loopback.
  const fs::path mes_client = bin_dir / "mes_client";
  ForeignRuns foreign;
  if (fs::exists(mes_client)) foreign = measure_foreign_client(mes_client, {domain}, tmp / "peg", foreign_runs)[0];
  client.reset();  // its participant goes before the daemon's, so the daemon drains without a live peer
  const int term_code = daemon->terminate();
  daemon.reset();

  // ---- Daemon 2: same data dir (the finished job is fetched from the store), UDP loopback only on both sides. ----
  std::vector<std::string> udp_args = common;
  udp_args.insert(udp_args.end(), {"--participant-profile", "tandem_participant_udp"});
  started = SteadyClock::now();
  daemon = std::make_unique<DaemonProcess>(tandemd, udp_args, log);
  Client::Settings udp_settings = shm_settings;
  udp_settings.participant_profile = "tandem_participant_udp";
  client = std::make_unique<Client>(udp_settings);
  const double udp_startup_s = wait_daemon(*client, *daemon, log, started);
  const FetchTimes udp = measure_fetch(udp_settings, big, tmp / "fetched-udp", repeat);
  client.reset();
  daemon->kill9();
  daemon.reset();

  // ---- Daemon 3, fresh store: a soak of small jobs, 100 at a time, and the idle RSS after each hundred. ----
  std::vector<std::pair<int, Memory>> soak_rss;
  t0 = SteadyClock::now();
  {
    const std::vector<std::string> soak_args{"--data-dir", (tmp / "data-soak").string(), "--domain",
                                             std::to_string(domain), "--workers", std::to_string(workers)};
    daemon = std::make_unique<DaemonProcess>(tandemd, soak_args, log);
    client = std::make_unique<Client>(shm_settings);
    wait_daemon(*client, *daemon, log, SteadyClock::now());
    std::this_thread::sleep_for(2s);
    soak_rss.emplace_back(0, memory_of(daemon->pid()));
    for (int done = 0; done < soak_jobs;) {
      const int batch = std::min(100, soak_jobs - done);
      std::vector<std::string> ids;
      for (int i = 0; i < batch; ++i)
        ids.push_back(submit(*client, tandem::client::make_request(tmp / "peg", peg_options, client->client_id())));
      for (const auto& id : ids) wait_done(*client, id);
      done += batch;
      std::this_thread::sleep_for(2s);
      soak_rss.emplace_back(done, memory_of(daemon->pid()));
    }
    client.reset();
    daemon->kill9();
    daemon.reset();
  }
  const double soak_s = seconds_since(t0);

  // ---- Daemons 4-6, fresh stores, domains D..D+2: the Cyclone client against the shipped writer heartbeats
  // (100 ms), Fast DDS's default (3 s: why they are set) and 20 ms, runs interleaved. ----
  struct Variant {
    std::string name, profile;
    ForeignRuns runs;
  };
  std::vector<Variant> variants;
  if (fs::exists(mes_client)) {
    std::ifstream in(tandem::idl::resolve_profile_file(""));
    const std::string shipped((std::istreambuf_iterator<char>(in)), {});
    const std::regex period("<heartbeatPeriod>.*?</heartbeatPeriod>");
    variants = {{"100 ms (shipped)", shipped, {}},
                {"Fast DDS's default 3 s", std::regex_replace(shipped, std::regex("<times>.*?</times>"), ""), {}},
                {"20 ms", std::regex_replace(shipped, period,
                                             "<heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>"),
                 {}}};
    std::vector<std::unique_ptr<DaemonProcess>> daemons;
    std::vector<int> domains;
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const fs::path profile = tmp / ("profile" + std::to_string(v) + ".xml");
      std::ofstream(profile) << variants[v].profile;
      domains.push_back(domain + static_cast<int>(v));
      daemons.push_back(std::make_unique<DaemonProcess>(
          tandemd,
          std::vector<std::string>{"--data-dir", (tmp / ("data-hb" + std::to_string(v))).string(), "--domain",
                                   std::to_string(domains.back()), "--profile", profile.string()},
          log));
    }
    // No Fast DDS client here: this process has loaded the shipped profiles, whose names the copies repeat. The
    // Cyclone client waits for the daemon itself and times only from its request on.
    std::this_thread::sleep_for(1s);
    for (auto& d : daemons) d->require_running(log);
    const auto runs = measure_foreign_client(mes_client, domains, tmp / "peg", foreign_runs);
    for (std::size_t v = 0; v < variants.size(); ++v) variants[v].runs = runs[v];
  }

  // ---- Report. ----
  std::uint64_t total_bytes = 0;
  std::string largest;
  std::uint64_t largest_size = 0;
  std::string listing;
  for (const auto& f : shm.files) {
    total_bytes += f.size;
    listing += (listing.empty() ? "" : ", ") + f.file_name + " " + std::to_string(f.size) + " B";
    if (f.size > largest_size) largest_size = f.size, largest = f.file_name;
  }
  const double mib = 1024.0 * 1024.0;
  if (largest_size < 8u * 1024 * 1024)
    std::fprintf(stderr, "bench_service: warning: the largest artifact is %.2f MiB, under 8 MiB (raise --plate-mm)\n",
                 static_cast<double>(largest_size) / mib);
  std::string cmd;
  for (int i = 0; i < argc; ++i) cmd += (i ? " " : "") + std::string(argv[i]);

  // The machine is shared (2 cores here): the load average says how much of the timing is other people's work.
  std::string load = "?";
  std::getline(std::ifstream("/proc/loadavg"), load);
  std::printf("command: %s\n\n", cmd.c_str());
  std::printf("tandemd --workers %zu, DDS domain %d, %u hardware threads, load average at the end %s; daemon up and discovered in %.2f s (SHM "
              "profile) / %.2f s (UDP profile); SIGTERM exit code %d\n\n",
              workers, domain, std::thread::hardware_concurrency(), load.c_str(), startup_s, udp_startup_s, term_code);
  std::printf("| measurement | value | target | met |\n|---|---|---|---|\n");
  const double p50c = percentile(lat.change_ms, 0.5), p99c = percentile(lat.change_ms, 0.99);
  std::printf("| status latency, stage/state changes (n=%zu, %d stool jobs): p50 | %.2f ms | | |\n", lat.change_ms.size(),
              latency_jobs, p50c);
  std::printf("| status latency, stage/state changes: p99 | %.2f ms | < 50 ms | %s |\n", p99c, verdict(p99c < 50));
  const double p50a = percentile(lat.all_ms, 0.5), p99a = percentile(lat.all_ms, 0.99);
  std::printf("| status latency, every live sample (n=%zu): p50 / p99 / max | %.2f / %.2f / %.2f ms | p99 < 50 ms | %s |\n",
              lat.all_ms.size(), p50a, p99a, percentile(lat.all_ms, 1.0), verdict(p99a < 50));
  for (const auto* f : {&shm, &udp}) {
    const char* how = f == &shm ? "SHM" : "UDP loopback";
    const double med = tandem::bench::median(f->warm_s), worst = percentile(f->warm_s, 1.0);
    std::printf("| fetch %.2f MiB (%s %.2f MiB + %zu small files) over %s, matched client: median / max of %zu | "
                "%.0f / %.0f ms | < 1 s | %s |\n",
                static_cast<double>(total_bytes) / mib, largest.c_str(), static_cast<double>(largest_size) / mib,
                f->files.size() - 1, how, f->warm_s.size(), med * 1e3, worst * 1e3, verdict(worst < 1.0));
    std::printf("| the same, first fetch of a new client (artifact endpoints matched inside it): median / max of %zu | "
                "%.0f / %.0f ms | < 1 s | %s |\n",
                f->first_s.size(), tandem::bench::median(f->first_s) * 1e3, percentile(f->first_s, 1.0) * 1e3,
                verdict(percentile(f->first_s, 1.0) < 1.0));
    std::printf("| the same, fetches that stalled (not complete within %lld s) | %d of %d | 0 | %s |\n",
                static_cast<long long>(kFetchTimeout.count()), f->failed, 2 * repeat, verdict(f->failed == 0));
  }
  {
    std::uint64_t stl = 0, all = 0;
    std::size_t stls = 0;
    for (const auto& f : fixture_fetch.files) {
      all += f.size;
      if (f.file_name.size() > 4 && f.file_name.compare(f.file_name.size() - 4, 4, ".stl") == 0) stl += f.size, ++stls;
    }
    const double worst = percentile(fixture_fetch.warm_s, 1.0);
    std::printf("| fetch a real fixture job (peg `--stages fixture`, %.1f s): %zu STL(s) %.1f KiB of %.1f KiB in %zu files, "
                "matched client: median / max of %zu (%d stalled) | %.0f / %.0f ms | < 1 s | %s |\n",
                fixture_job_s, stls, static_cast<double>(stl) / 1024.0, static_cast<double>(all) / 1024.0,
                fixture_fetch.files.size(), fixture_fetch.warm_s.size(), fixture_fetch.failed,
                tandem::bench::median(fixture_fetch.warm_s) * 1e3, worst * 1e3,
                verdict(stls > 0 && worst < 1.0 && fixture_fetch.failed == 0));
  }
  if (!cancel_ms.empty())
    std::printf("| cancel 1 s into the grasp stage → CANCELLED status (n=%zu, %d finished first): median / max | %.1f / %.1f ms "
                "| ≤ 1 s | %s |\n",
                cancel_ms.size(), cancel_missed, tandem::bench::median(cancel_ms), percentile(cancel_ms, 1.0),
                verdict(percentile(cancel_ms, 1.0) <= 1000.0));
  const int load_total = load_clients * load_each;
  std::printf(
      "| %d clients x %d peg `--stages load` jobs submitted at once: succeeded / distinct jobs / jobs a fresh "
      "client lists | %d / %d / %d of %d | all | %s |\n",
      load_clients, load_each, crowd.succeeded, crowd.distinct, crowd.listed, load_total,
      verdict(crowd.succeeded == load_total && crowd.distinct == load_total && crowd.listed == load_total &&
              crowd.error.empty()));
  if (!crowd.latency_ms.empty()) {
    const double p99l = percentile(crowd.latency_ms, 0.99);
    std::printf(
        "| the same: status latency, every live sample of every client (n=%zu): p50 / p99 / max | %.2f / %.2f / "
        "%.2f ms | p99 < 50 ms | %s |\n",
        crowd.latency_ms.size(), percentile(crowd.latency_ms, 0.5), p99l, percentile(crowd.latency_ms, 1.0),
        verdict(p99l < 50));
  }
  std::printf("| the same: from the start line to the last job's end | %.1f s | | |\n", crowd.seconds);
  if (!crowd.error.empty()) std::printf("| the same: first client error | %s | none | **no** |\n", crowd.error.c_str());
  const auto foreign_row = [&](const std::string& what, const ForeignRuns& r, bool target) {
    if (r.first_ms.empty()) {
      std::printf("| %s | every run failed: %s | | |\n", what.c_str(), r.failure.c_str());
      return;
    }
    const double p99 = percentile(r.first_ms, 0.99);
    std::printf("| %s, %zu runs (%d failed): p50 / p99 / max | %.1f / %.1f / %.1f ms | %s | %s |\n", what.c_str(),
                r.first_ms.size(), r.failed, percentile(r.first_ms, 0.5), p99, percentile(r.first_ms, 1.0),
                target ? "p99 < 200 ms" : "", target ? verdict(p99 < 200 && r.failed == 0) : "");
  };
  if (!fs::exists(mes_client)) std::printf("| first status at a Cyclone DDS client | mes_client not built | | |\n");
  for (const auto& v : variants)
    foreign_row("first status at a Cyclone DDS client (examples/mes_client, a fresh process per run, UDP loopback), "
                "fresh daemon, writer heartbeat " + v.name,
                v.runs, v.name == variants.front().name);
  if (fs::exists(mes_client))
    foreign_row("the same, shipped profile, after the " + std::to_string(latency_jobs + jobs + serial_jobs + 6 +
                                                                         load_total) +
                    " jobs above (their status and result history goes to the new reader first)",
                foreign, true);
  std::printf("| jobs per minute, %d peg `--stages load` jobs submitted back to back | %.0f | | |\n", jobs,
              jobs * 60.0 / batch_s);
  std::printf("| jobs per minute, %d peg `--stages load` jobs one at a time (submit, watch to the end) | %.0f | | |\n",
              serial_jobs, serial_jobs * 60.0 / serial_s);
  // The target is in MB (10^6 bytes); VmRSS is in KiB.
  auto rss_row = [&](const std::string& when, const Memory& m, bool target) {
    std::printf("| daemon VmRSS idle %s | %s | %s | %s |\n", when.c_str(), m.text().c_str(), target ? "< 100 MB" : "",
                target ? verdict(m.rss_mib * mib < 100e6) : "");
  };
  rss_row("after start-up", mem_start, true);
  rss_row("after the " + std::to_string(latency_jobs) + " stool precedence jobs", mem_latency, true);
  rss_row("after those and the " + std::to_string(jobs + serial_jobs) + " peg load jobs", mem_jobs, true);
  rss_row("after the plates job and " + std::to_string(2 * repeat) + " fetches", mem_fetch, false);
  rss_row("after those and the " + std::to_string(load_total) + " jobs of the " + std::to_string(load_clients) +
              " clients",
          mem_crowd, false);
  std::printf("| daemon VmHWM (peak RSS) over the SHM run | %.1f MiB | | |\n", mem_fetch.hwm_mib);
  for (const auto& [n, m] : soak_rss)
    rss_row("of a fresh daemon after " + std::to_string(n) + " of a soak of " + std::to_string(soak_jobs) +
                " peg `--stages load` jobs (" + std::to_string(static_cast<int>(soak_s)) + " s in all)",
            m, true);
  std::printf("\nWhat was fetched: job %s (%d x %d x 5 mm plates on each other, `--stages precedence`, %.1f s): %s; "
              "%.2f MiB in all. The plates' precedence.json, sized by its contact points, is the 8 MB artifact (real fixture "
              "STLs of the shared assemblies are 0.2-0.6 MB; the fixture row fetches one): the fetch path (1 MiB "
              "chunks, SHA-256 on both sides, files written) does not look at the content.\n",
              big.c_str(), plate_mm, plate_mm, big_job_s, listing.c_str(), static_cast<double>(total_bytes) / mib);
  std::printf("Latency = client wall clock in the watch callback - the sample's stamp_ns (taken by the daemon just "
              "before DataWriter::write); the first callback of each watch (the retained current status) is not "
              "counted. Fetch times are Client::fetch end to end (request, chunks, reassembly, SHA-256, files "
              "written); %d fresh clients of two fetches each per transport; the UDP run is a second tandemd on the same data dir with --participant-profile "
              "tandem_participant_udp and UDP-only clients.\n",
              repeat);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
  if (has_flag(argc, argv, "--help")) {
    std::printf(
        "usage: %s [--repeat N] [--workers K] [--jobs N] [--latency-jobs N] [--plate-mm L] [--load-clients N] "
        "[--load-jobs N] [--soak-jobs N] [--foreign-runs N] [--domain D] [--keep]\n",
        argv[0]);
    return 0;
  }
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    // The daemon was SIGKILLed by its destructor during unwinding; nothing is left running.
    std::fprintf(stderr, "bench_service: error: %s\n", e.what());
    return 1;
  }
}
