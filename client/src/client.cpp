#include "tandem/client/client.h"

#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>

#include "tandem/idl/dds.h"
#include "tandem/idl/sha256.h"
#include "tandem/planner/geometry/formats.h"

namespace tandem::client {
namespace fs = std::filesystem;
namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

std::string random_hex(std::size_t bytes) {
  static thread_local std::mt19937_64 rng{std::random_device{}() ^ static_cast<std::uint64_t>(getpid())};
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < bytes; ++i) {
    const auto b = static_cast<unsigned>(rng() & 0xff);
    s += digits[b >> 4], s += digits[b & 15];
  }
  return s;
}

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ClientError(file.string() + ": cannot read the file");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

JobInfo to_info(const idl::JobStatus& s) {
  JobInfo j;
  j.job_id = s.job_id();
  j.request_id = s.request_id();
  j.client_id = s.client_id();
  j.state = s.state();
  j.stage = s.stage();
  j.message = s.message();
  j.reason = s.reason();
  j.error = s.error();
  j.fraction = s.fraction();
  j.heartbeat = s.heartbeat();
  j.stamp_ns = s.stamp_ns();
  j.created_ns = s.created_ns();
  return j;
}

std::string default_client_id() {
  char host[256] = "host";
  gethostname(host, sizeof host - 1);
  const char* user = std::getenv("USER");
  return std::string(user ? user : "user") + "@" + host + ":" + std::to_string(getpid());
}

}  // namespace

std::string JobInfo::state_word() const { return idl::state_word(state); }
bool JobInfo::terminal() const { return idl::is_terminal(state); }

idl::JobRequest make_request(const fs::path& path, const SubmitOptions& options, const std::string& client_id) {
  // One STEP file is an assembly of its own; its settings are the ones in its folder (as `tandem plan` reads them).
  const bool single = fs::is_regular_file(path) && planner::is_step_file(path);
  if (!single && !fs::is_directory(path))
    throw ClientError(path.string() + (fs::exists(path) ? ": expected an assembly folder or a STEP file"
                                                        : ": assembly folder does not exist"));
  const fs::path dir = single ? (path.parent_path().empty() ? fs::path(".") : path.parent_path()) : path;
  idl::JobRequest r;
  r.request_id(random_hex(16));
  r.client_id(client_id);
  r.unit(options.unit);
  r.workcell(options.workcell);
  r.seed(options.seed);
  r.stages(options.stages);
  std::vector<fs::path> files;
  if (single) files.push_back(path);
  for (const auto& e : fs::directory_iterator(dir)) {
    if (single) break;
    const std::string ext = lower(e.path().extension().string());
    const auto& known = planner::mesh_extensions();
    if (e.is_regular_file() && std::find(known.begin(), known.end(), ext) != known.end()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const std::string bytes = read_file(f);
    idl::MeshPart p;
    p.name(f.stem().string());
    p.format(lower(f.extension().string()).substr(1));
    p.declared_size(bytes.size());
    p.data().assign(bytes.begin(), bytes.end());
    r.parts().push_back(std::move(p));
  }
  if (fs::exists(dir / "assembly.json")) r.assembly_json(read_file(dir / "assembly.json"));
  if (options.repair || !options.stage_options.empty()) {
    // The daemon reads repair and stage options from assembly.json: the request carries the user's file with the
    // keys added.
    nlohmann::json settings = nlohmann::json::object();
    if (!r.assembly_json().empty()) {
      try {
        settings = nlohmann::json::parse(r.assembly_json());
      } catch (const nlohmann::json::exception& e) {
        throw ClientError((dir / "assembly.json").string() + ": not valid JSON (" + e.what() + ")");
      }
      if (!settings.is_object()) throw ClientError((dir / "assembly.json").string() + ": expected a JSON object");
    }
    if (options.repair) settings["repair"] = true;
    for (const auto& [stage, values] : options.stage_options.items())
      for (const auto& [key, value] : values.items()) settings["stage_options"][stage][key] = value;
    r.assembly_json(settings.dump(2) + "\n");
  }
  if (fs::exists(dir / "config.json")) r.config_json(read_file(dir / "config.json"));
  return r;
}

/// One file being reassembled from chunks.
struct Incoming {
  std::string sha256;
  std::uint64_t size = 0;
  std::uint32_t count = 0;
  std::map<std::uint32_t, std::vector<unsigned char>> chunks;
};

struct Client::Impl : dds::DataReaderListener {
  Settings settings;
  std::unique_ptr<idl::Dds> dds;
  dds::DataReader* status_reader = nullptr;
  dds::DataWriter* request_writer = nullptr;
  dds::DataWriter* cancel_writer = nullptr;
  dds::DataWriter* fetch_writer = nullptr;
  dds::DataReader* artifact_reader = nullptr;

  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::string, JobInfo> jobs;  // latest status per job
  std::uint64_t samples = 0;            // status samples seen, for list's quiet period
  std::map<std::string, std::uint64_t> received;  // per job: the value of `samples` when its latest sample came
  Clock::time_point last_sample = Clock::now();
  // Fetch in progress (one at a time per client).
  std::string fetch_id;
  std::string fetch_error;
  std::uint32_t file_count = 0;
  bool fetch_answered = false;
  std::map<std::string, Incoming> incoming;

  void on_data_available(dds::DataReader* reader) override {
    dds::SampleInfo info;
    if (reader == status_reader) {
      idl::JobStatus s;
      while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> lock(mutex);
        jobs[s.job_id()] = to_info(s);
        received[s.job_id()] = ++samples;
        last_sample = Clock::now();
      }
    } else if (reader == artifact_reader) {
      idl::ArtifactChunk c;
      while (reader->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> lock(mutex);
        if (c.fetch_id() != fetch_id) continue;  // another client's fetch
        fetch_answered = true;
        if (!c.error().empty()) {
          fetch_error = c.error();
          continue;
        }
        file_count = c.file_count();
        Incoming& in = incoming[c.file_name()];
        in.sha256 = c.sha256();
        in.size = c.total_size();
        in.count = c.count();
        in.chunks[c.index()] = std::move(c.data());
      }
    }
    cv.notify_all();
  }

  /// `w`, created on first use; a refusal (with security: the identity may not publish the topic) is a ClientError.
  dds::DataWriter& writer(dds::DataWriter*& w, idl::Topic t) {
    try {
      if (!w) w = dds->writer(t);
    } catch (const std::exception& e) {
      throw ClientError(e.what());
    }
    return *w;
  }

  /// Waits until `writer` reaches the daemon; throws a one-line reason otherwise.
  void require_matched(dds::DataWriter& writer, const char* what) {
    if (!idl::wait_matched(writer, settings.discovery_timeout))
      throw ClientError(std::string("no tandemd answers ") + what + " on DDS domain " + std::to_string(dds->domain()) +
                        " (is the daemon running with the same --domain and --security?)");
  }
  void require_daemon() {
    if (!idl::wait_matched(*status_reader, settings.discovery_timeout))
      throw ClientError("no tandemd found on DDS domain " + std::to_string(dds->domain()) +
                        " (is the daemon running with the same --domain and --security?)");
  }

  /// Waits (lock held on `mutex`) until `done()` or until the retained status history has stopped arriving: no
  /// sample for `quiet` since the daemon matched (TRANSIENT_LOCAL delivers it right after matching); at most `bound`.
  template <class Pred>
  bool wait_for_history(std::unique_lock<std::mutex>& lock, std::chrono::milliseconds bound, Pred done,
                        std::chrono::milliseconds quiet = std::chrono::milliseconds(1500)) {
    const auto end = Clock::now() + bound;
    last_sample = std::max(last_sample, Clock::now());
    while (!done()) {
      const auto now = Clock::now();
      if (now >= end || now - last_sample >= quiet) return false;
      cv.wait_for(lock, quiet / 5);
    }
    return true;
  }

  bool complete() const {
    if (file_count == 0 || incoming.size() < file_count) return false;
    for (const auto& [name, in] : incoming)
      if (in.chunks.size() < in.count) return false;
    return true;
  }
};

Client::Client() : Client(Settings{}) {}

Client::Client(Settings settings) : impl_(std::make_unique<Impl>()) {
  impl_->settings = std::move(settings);
  if (impl_->settings.client_id.empty()) impl_->settings.client_id = default_client_id();
  try {
    const Settings& s = impl_->settings;
    impl_->dds = std::make_unique<idl::Dds>(idl::resolve_domain(s.domain), idl::resolve_profile_file(s.profile_file),
                                            s.participant_profile, idl::SecurityConfig{s.security_dir, s.identity});
    impl_->status_reader = impl_->dds->reader(idl::Topic::Status, impl_.get());
  } catch (const ClientError&) {
    throw;
  } catch (const std::exception& e) {
    throw ClientError(e.what());
  }
}

Client::~Client() {
  if (impl_ && impl_->dds) impl_->dds.reset();  // before the listener (impl_) goes away
}

const std::string& Client::client_id() const { return impl_->settings.client_id; }
int Client::domain() const { return impl_->dds->domain(); }

JobInfo Client::submit(const idl::JobRequest& request, std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  d.require_matched(d.writer(d.request_writer, idl::Topic::Request), "job requests");
  d.require_daemon();
  idl::JobRequest copy = request;
  std::uint64_t before = 0;
  {
    std::lock_guard<std::mutex> lock(d.mutex);
    before = d.samples;
  }
  if (!d.request_writer->write(&copy)) throw ClientError("cannot send the job request (DDS write failed)");
  // Wait for the daemon's answer: a status of this request_id published after the write (a resubmission gets its
  // job's status again; a different request under a used request_id is refused under a job id of its own).
  const auto end = Clock::now() + timeout;
  std::unique_lock<std::mutex> lock(d.mutex);
  for (;;) {
    for (const auto& [id, j] : d.jobs)
      if (j.request_id == request.request_id() && d.received[id] > before) return j;
    if (d.cv.wait_until(lock, end) == std::cv_status::timeout)
      throw ClientError("the daemon did not acknowledge request " + request.request_id() + " within " +
                        std::to_string(timeout.count() / 1000) + " s");
  }
}

JobInfo Client::status(const std::string& job_id, std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  d.require_daemon();
  std::unique_lock<std::mutex> lock(d.mutex);
  // Until the first status sample arrives the history may simply not have been delivered yet (a daemon that has
  // just started, a loaded machine): only a flowing history that went quiet proves the job unknown early.
  const auto quiet = d.samples > 0 ? std::chrono::milliseconds(1500) : timeout;
  if (!d.wait_for_history(lock, timeout, [&] { return d.jobs.count(job_id) > 0; }, quiet))
    throw ClientError("unknown job '" + job_id + "' (no daemon on domain " + std::to_string(d.dds->domain()) +
                      " published it)");
  return d.jobs.at(job_id);
}

JobInfo Client::watch(const std::string& job_id, const std::function<void(const JobInfo&)>& on_update,
                      std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  JobInfo last = status(job_id);
  if (on_update) on_update(last);
  const auto end = Clock::now() + timeout;
  std::unique_lock<std::mutex> lock(d.mutex);
  while (!last.terminal()) {
    const std::uint64_t seen = d.samples;
    if (!d.cv.wait_until(lock, end, [&] { return d.samples != seen; }))
      throw ClientError("job " + job_id + " did not finish within " + std::to_string(timeout.count() / 1000) + " s");
    const JobInfo& now = d.jobs.at(job_id);
    if (now.heartbeat == last.heartbeat && now.stamp_ns == last.stamp_ns) continue;  // another job's sample
    last = now;
    if (on_update) {
      lock.unlock();
      on_update(last);
      lock.lock();
    }
  }
  return last;
}

JobInfo Client::cancel(const std::string& job_id, std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  const JobInfo current = status(job_id);
  if (current.terminal()) return current;
  d.require_matched(d.writer(d.cancel_writer, idl::Topic::Cancel), "cancel requests");
  idl::CancelRequest c;
  c.job_id(job_id);
  c.client_id(d.settings.client_id);
  if (!d.cancel_writer->write(&c)) throw ClientError("cannot send the cancel request (DDS write failed)");
  std::unique_lock<std::mutex> lock(d.mutex);
  if (!d.cv.wait_for(lock, timeout, [&] { return d.jobs.at(job_id).terminal(); }))
    throw ClientError("job " + job_id + " was not cancelled within " + std::to_string(timeout.count() / 1000) + " s");
  return d.jobs.at(job_id);
}

std::vector<JobInfo> Client::list(std::chrono::milliseconds quiet) {
  Impl& d = *impl_;
  d.require_daemon();
  std::unique_lock<std::mutex> lock(d.mutex);
  d.wait_for_history(lock, quiet * 10, [] { return false; }, quiet);
  std::vector<JobInfo> out;
  for (const auto& [id, j] : d.jobs) out.push_back(j);
  std::sort(out.begin(), out.end(), [](const JobInfo& a, const JobInfo& b) {
    return a.created_ns != b.created_ns ? a.created_ns < b.created_ns : a.job_id < b.job_id;
  });
  return out;
}

std::vector<FetchedFile> Client::fetch(const std::string& job_id, const fs::path& out_dir,
                                       std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  if (!d.artifact_reader) d.artifact_reader = d.dds->reader(idl::Topic::Artifact, &d);
  d.require_matched(d.writer(d.fetch_writer, idl::Topic::Fetch), "fetch requests");
  if (!idl::wait_matched(*d.artifact_reader, d.settings.discovery_timeout))
    throw ClientError("no tandemd publishes artifacts on DDS domain " + std::to_string(d.dds->domain()));
  idl::FetchRequest f;
  f.fetch_id(random_hex(12));
  f.job_id(job_id);
  f.client_id(d.settings.client_id);
  {
    std::lock_guard<std::mutex> lock(d.mutex);
    d.fetch_id = f.fetch_id();
    d.fetch_error.clear();
    d.file_count = 0;
    d.fetch_answered = false;
    d.incoming.clear();
  }
  const auto end = Clock::now() + timeout;
  std::unique_lock<std::mutex> lock(d.mutex);
  // The artifact writer is VOLATILE: if the daemon's side of the match lags ours, the first answer can miss us.
  // Ask again while nothing has arrived; chunks are keyed by (file, index), so a repeat answer is harmless.
  while (!d.complete() && d.fetch_error.empty()) {
    if (!d.fetch_answered) {
      lock.unlock();
      const bool sent = d.fetch_writer->write(&f);
      lock.lock();
      if (!sent) throw ClientError("cannot send the fetch request for job " + job_id + " (DDS write failed)");
    }
    const auto wake = std::min(end, Clock::now() + std::chrono::seconds(2));
    d.cv.wait_until(lock, wake, [&] { return d.complete() || !d.fetch_error.empty(); });
    if (Clock::now() >= end && !d.complete())
      throw ClientError("fetch of job " + job_id + " did not complete within " +
                        std::to_string(timeout.count() / 1000) + " s");
  }
  if (!d.fetch_error.empty()) throw ClientError(d.fetch_error);
  std::map<std::string, Incoming> files = std::move(d.incoming);
  d.incoming.clear();
  d.fetch_id.clear();
  lock.unlock();

  std::vector<FetchedFile> out;
  for (auto& [name, in] : files) {
    std::vector<unsigned char> bytes;
    bytes.reserve(in.size);
    for (auto& [index, chunk] : in.chunks) bytes.insert(bytes.end(), chunk.begin(), chunk.end());
    const std::string sha = idl::sha256_hex(bytes.data(), bytes.size());
    if (bytes.size() != in.size || sha != in.sha256)
      throw ClientError(name + ": SHA-256 / size mismatch after transfer (expected " + in.sha256 + ", " +
                        std::to_string(in.size) + " bytes; got " + sha + ", " + std::to_string(bytes.size()) + ")");
    const fs::path rel = fs::path(name).lexically_normal();
    if (rel.is_absolute() || (!rel.empty() && *rel.begin() == ".."))
      throw ClientError(name + ": artifact name leaves the output folder");
    const fs::path file = out_dir / rel, tmp = file.string() + ".tmp";
    fs::create_directories(file.parent_path());
    {
      std::ofstream o(tmp, std::ios::binary);
      o.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      if (!o.flush()) throw ClientError(file.string() + ": cannot write the file");
    }
    fs::rename(tmp, file);
    out.push_back({name, in.size, sha});
  }
  return out;
}

}  // namespace tandem::client
