#include "daemon.h"

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <malloc.h>

#include <chrono>
#include <optional>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "ros_trajectory.h"
#include "tandem/idl/sha256.h"
#include "tandem/planner/error.h"
#include "tandem/pipeline/pipeline.h"

namespace tandem::server {
namespace fs = std::filesystem;
namespace dds = eprosima::fastdds::dds;

namespace {

constexpr std::size_t kChunkBytes = 1u << 20;  // below the 4 MiB SHM message size: one chunk, one message
constexpr auto kHeartbeat = std::chrono::seconds(1);
constexpr auto kProgressThrottle = std::chrono::milliseconds(200);

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

void log(const std::string& line) {
  std::fprintf(stderr, "tandemd: %s\n", line.c_str());
  std::fflush(stderr);
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_bytes(const fs::path& file, const void* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out.flush()) throw std::runtime_error(file.string() + ": cannot write the file");
}

/// Every regular file under `out`, relative paths with '/', sorted (the fetch order).
std::vector<ArtifactRecord> list_artifacts(const fs::path& out) {
  std::vector<ArtifactRecord> files;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    files.push_back({fs::relative(e.path(), out).generic_string(), static_cast<std::uint64_t>(e.file_size()),
                     idl::sha256_file(e.path())});
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.file_name < b.file_name; });
  return files;
}

/// Wall time of every stage of a run, load first (what the store keeps per job).
std::vector<std::pair<std::string, double>> stage_seconds(const pipeline::PlanResult& r) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& s : r.stages) out.emplace_back(s.name, s.seconds);
  return out;
}

idl::JobStatus to_status(const JobRecord& j) {
  idl::JobStatus s;
  s.job_id(j.job_id);
  s.request_id(j.request_id);
  s.client_id(j.client_id);
  s.state(j.state);
  s.stage(j.stage);
  s.fraction(j.fraction);
  s.message(j.message);
  s.reason(j.reason);
  s.error(j.error);
  s.created_ns(j.created_ns);
  return s;
}

/// A request refused before acceptance: FAILED with reason invalid_request and `why` as the error.
void mark_refused(JobRecord& j, const std::string& why) {
  j.state = idl::JobState::FAILED;
  j.reason = "invalid_request";
  j.error = why;
  j.message = "request refused";
}

}  // namespace

/// Runtime state of a job a worker is running.
struct Daemon::Active {
  planner::CancelToken token;
  bool cancelled = false;  // by a client; guarded by jobs_mutex_
  bool shutdown = false;   // by SIGTERM; guarded by jobs_mutex_
  std::mutex mutex;        // guards `record` and `last_publish`
  JobRecord record;
  std::chrono::steady_clock::time_point last_publish;
};

/// Wakes the inbox thread; DDS listener callbacks do nothing else, so a slow request never stalls DDS threads.
class Daemon::Listener final : public dds::DataReaderListener {
 public:
  explicit Listener(Daemon& d) : d_(d) {}
  void on_data_available(dds::DataReader*) override {
    {
      std::lock_guard<std::mutex> lock(d_.inbox_mutex_);
      d_.inbox_ready_ = true;
    }
    d_.inbox_cv_.notify_one();
  }

 private:
  Daemon& d_;
};

/// Forwards pipeline progress to the status topic: at once on a stage change, else at most every 200 ms.
class Daemon::JobProgress final : public planner::ProgressSink {
 public:
  JobProgress(Daemon& d, std::shared_ptr<Active> a) : d_(d), a_(std::move(a)) {}
  void progress(const std::string& stage, double fraction, const std::string& message) override {
    std::unique_lock<std::mutex> lock(a_->mutex);
    const bool changed = stage != a_->record.stage;
    a_->record.stage = stage;
    a_->record.fraction = fraction;
    a_->record.message = message;
    const auto now = std::chrono::steady_clock::now();
    if (!changed && fraction < 1.0 && now - a_->last_publish < kProgressThrottle) return;
    a_->last_publish = now;
    const JobRecord snapshot = a_->record;
    lock.unlock();
    {
      std::lock_guard<std::mutex> jobs(d_.jobs_mutex_);  // never a RUNNING sample after a CANCELLED one
      if (a_->cancelled) return;
      if (changed) d_.store_->update_state(snapshot);  // the last stage reached survives a crash, for `status`
      d_.publish(snapshot);
    }
    // Outside jobs_mutex_: cancel, SIGTERM and the heartbeat take it while this job waits.
    if (changed && stage == d_.options_.pause_stage) pause();
  }

 private:
  void pause() {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(d_.options_.pause_seconds);
    while (std::chrono::steady_clock::now() < end && !a_->token.cancelled())
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  Daemon& d_;
  std::shared_ptr<Active> a_;
};

Daemon::Daemon(DaemonOptions options) : options_(std::move(options)) {}

Daemon::~Daemon() { stop(); }

fs::path Daemon::job_dir(const std::string& job_id) const { return options_.data_dir / "jobs" / job_id; }

void Daemon::start() {
  fs::create_directories(options_.data_dir / "jobs");
  store_ = std::make_unique<JobStore>(options_.data_dir / "jobs.db");
  executor_ = std::make_unique<planner::ThreadPoolExecutor>(0);
  dds_ = std::make_unique<idl::Dds>(options_.domain, options_.profile_file, options_.participant_profile,
                                    options_.security);
  listener_ = std::make_unique<Listener>(*this);
  status_writer_ = dds_->writer(idl::Topic::Status);
  result_writer_ = dds_->writer(idl::Topic::Result);
  artifact_writer_ = dds_->writer(idl::Topic::Artifact);
  trajectory_writer_ = dds_->writer(idl::Topic::Trajectory);  // reserved (README "DDS interface")
  ros_trajectory_writer_ = dds_->writer(idl::Topic::RosTrajectory);
  recover();
  threads_.emplace_back(&Daemon::inbox_loop, this);
  threads_.emplace_back(&Daemon::fetch_loop, this);
  threads_.emplace_back(&Daemon::heartbeat_loop, this);
  for (std::size_t i = 0; i < std::max<std::size_t>(1, options_.workers); ++i)
    threads_.emplace_back(&Daemon::worker_loop, this);
  // Readers last: no request is taken before the store is recovered and the workers run.
  request_reader_ = dds_->reader(idl::Topic::Request, listener_.get());
  cancel_reader_ = dds_->reader(idl::Topic::Cancel, listener_.get());
  fetch_reader_ = dds_->reader(idl::Topic::Fetch, listener_.get());
  {
    std::lock_guard<std::mutex> lock(inbox_mutex_);
    inbox_ready_ = true;
  }
  inbox_cv_.notify_one();
  log("serving on DDS domain " + std::to_string(options_.domain) + ", data dir " + options_.data_dir.string() + ", " +
      std::to_string(options_.workers) + " workers");
}

void Daemon::recover() {
  // Finished jobs: republish their last status and result, so they stay visible and fetchable after a restart.
  // Unfinished jobs: queued again; run_job resumes them after their last stored stage checkpoint.
  for (JobRecord& j : store_->all()) {
    if (idl::is_terminal(j.state)) {
      publish(j);
      if (j.state != idl::JobState::FAILED || j.reason != "invalid_request") publish_result(j, store_->artifacts(j.job_id));
      continue;
    }
    j.state = idl::JobState::QUEUED;
    j.message = "resumed after a daemon restart (after its last stage checkpoint)";
    store_->update_state(j);
    publish(j);
    enqueue(j.job_id);
    log("resuming " + j.job_id);
  }
}

void Daemon::stop() {
  if (stopping_.exchange(true)) return;
  {
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    for (auto& [id, a] : active_) {
      a->shutdown = true;
      a->token.cancel();
    }
  }
  queue_cv_.notify_all();
  heartbeat_cv_.notify_all();
  inbox_cv_.notify_all();
  fetch_cv_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  dds_.reset();
  log("stopped");
}

void Daemon::enqueue(const std::string& job_id) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    queue_.push_back(job_id);
  }
  queue_cv_.notify_one();
}

void Daemon::publish(const JobRecord& job) {
  idl::JobStatus s = to_status(job);
  std::lock_guard<std::mutex> lock(publish_mutex_);
  s.heartbeat(++heartbeats_[job.job_id]);
  s.stamp_ns(now_ns());
  status_writer_->write(&s);
}

void Daemon::publish_result(const JobRecord& job, const std::vector<ArtifactRecord>& artifacts) {
  idl::JobResult r;
  r.job_id(job.job_id);
  const fs::path out = job_dir(job.job_id) / "out";
  r.report_json(fs::exists(out / "report.json") ? read_text(out / "report.json") : "");
  nlohmann::json summaries = nlohmann::json::object();
  try {
    for (auto& [stage, summary] : pipeline::read_summaries(out)) {
      summary.fields["text"] = summary.text;
      summaries[stage] = std::move(summary.fields);
    }
  } catch (const std::exception& e) {
    log(job.job_id + ": no stage summaries (" + e.what() + ")");
  }
  r.summary_json(summaries.dump());
  const auto outcome = idl::outcome_of(job.state, job.reason);
  r.outcome(planner::to_string(outcome.value_or(planner::Status::Failed)));
  for (const auto& a : artifacts) {
    idl::ArtifactInfo info;
    info.file_name(a.file_name);
    info.size(a.size);
    info.sha256(a.sha256);
    r.artifacts().push_back(info);
  }
  result_writer_->write(&r);
}

void Daemon::publish_trajectories(const std::string& job_id, const pipeline::PlanResult& result) {
  try {
    // Only what a verification stage passed: a robot cell must never run an unchecked trajectory by mistake.
    std::vector<pipeline::JointTrajectory> verified;
    std::size_t held_back = 0;
    for (auto& t : pipeline::joint_trajectories(result)) {
      if (t.verdict == "pass")
        verified.push_back(std::move(t));
      else
        ++held_back;
    }
    std::size_t sent = 0;
    for (auto& m : ros_trajectories(job_id, verified, now_ns())) sent += ros_trajectory_writer_->write(&m) ? 1 : 0;
    if (sent || held_back)
      log(job_id + ": published " + std::to_string(sent) + " of " + std::to_string(verified.size()) +
          " verified trajectories on " + idl::topic_name(idl::Topic::RosTrajectory) +
          (held_back ? ", held back " + std::to_string(held_back) + " not verified" : ""));
  } catch (const std::exception& e) {
    log(job_id + ": trajectories not published (" + e.what() + ")");
  }
}

void Daemon::inbox_loop() {
  while (!stopping_) {
    {
      std::unique_lock<std::mutex> lock(inbox_mutex_);
      inbox_cv_.wait_for(lock, std::chrono::milliseconds(500), [&] { return inbox_ready_ || stopping_.load(); });
      inbox_ready_ = false;
    }
    if (stopping_) break;  // stop accepting: requests still in the reader are never acknowledged
    dds::SampleInfo info;
    if (request_reader_) {
      idl::JobRequest req;
      while (request_reader_->take_next_sample(&req, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) handle_request(req);
    }
    if (cancel_reader_) {
      idl::CancelRequest c;
      while (cancel_reader_->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) handle_cancel(c);
    }
    if (fetch_reader_) {
      idl::FetchRequest f;
      while (fetch_reader_->take_next_sample(&f, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        {
          std::lock_guard<std::mutex> lock(fetch_mutex_);
          fetches_.push_back(f);
        }
        fetch_cv_.notify_one();
      }
    }
  }
}

void Daemon::handle_request(const idl::JobRequest& r) {
  try {
    const std::string fingerprint = request_fingerprint(r);
    if (!r.request_id().empty())
      if (auto existing = store_->find_by_request(r.request_id())) {
        const std::string conflict = request_conflict(*existing, r, fingerprint);
        if (conflict.empty()) {
          publish(*existing);  // a resubmission: same job, its current status again
          return;
        }
        // Refused under a job id of its own: the stored job keeps its status. Not stored, as the request_id is
        // taken; the same conflicting request gets the same answer again.
        JobRecord refused;
        refused.job_id = job_id_for(r.request_id() + "\n" + fingerprint);
        refused.request_id = r.request_id();
        refused.client_id = r.client_id();
        refused.created_ns = now_ns();
        mark_refused(refused, conflict);
        publish(refused);
        log(refused.job_id + " refused: " + conflict);
        return;
      }
    JobRecord j;
    if (r.request_id().empty()) {
      std::random_device rd;
      j.job_id = job_id_for("no-request-id/" + std::to_string(rd()) + std::to_string(now_ns()));
    } else {
      j.job_id = job_id_for(r.request_id());
    }
    j.request_id = r.request_id();
    j.client_id = r.client_id();
    j.unit = r.unit();
    j.workcell = r.workcell();
    j.seed = r.seed();
    j.stages = r.stages();
    j.assembly_json = r.assembly_json();
    j.config_json = r.config_json();
    j.created_ns = now_ns();
    j.fingerprint = fingerprint;
    const std::string reason = validate_request(r, options_.limits);
    if (!reason.empty()) {
      mark_refused(j, reason);
      // Refused requests are recorded (without their bytes) so a resubmission gets the same answer.
      if (!j.request_id.empty()) store_->insert(j, {});
      publish(j);
      log(j.job_id + " refused: " + reason);
      return;
    }
    std::vector<StoredPart> parts;
    parts.reserve(r.parts().size());
    for (const auto& p : r.parts()) parts.push_back({p.name(), p.format(), {p.data().begin(), p.data().end()}});
    j.state = idl::JobState::QUEUED;
    j.message = "queued";
    if (!store_->insert(j, parts)) {  // raced with an identical resubmission
      if (auto existing = store_->find_by_request(r.request_id())) publish(*existing);
      return;
    }
    publish(j);  // only after the commit: an acknowledged job is a stored job
    log(j.job_id + " accepted from " + j.client_id + " (" + std::to_string(parts.size()) + " parts)");
    enqueue(j.job_id);
  } catch (const std::exception& e) {
    log("request " + r.request_id() + ": " + e.what());
  }
}

void Daemon::handle_cancel(const idl::CancelRequest& c) {
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  auto rec = store_->get(c.job_id());
  if (!rec) {
    log("cancel of unknown job " + c.job_id());
    return;
  }
  if (!idl::is_terminal(rec->state)) {
    // Published at once rather than when the stage notices the token: CANCELLED within 1 s however long the
    // current loop iteration takes. The worker discards whatever the interrupted run returns.
    rec->state = idl::JobState::CANCELLED;
    rec->reason = "cancelled";
    rec->error = "cancelled by " + (c.client_id().empty() ? std::string("a client") : c.client_id());
    rec->message = "cancelled";
    if (auto it = active_.find(c.job_id()); it != active_.end()) {
      it->second->cancelled = true;
      it->second->token.cancel();
      std::lock_guard<std::mutex> al(it->second->mutex);
      rec->stage = it->second->record.stage;
      rec->fraction = it->second->record.fraction;
    }
    store_->update_state(*rec);
    log(rec->job_id + " cancelled");
  }
  publish(*rec);
}

namespace {
/// The next item of a work queue, or nothing once `stopping` is set (the waiting threads then exit).
template <class T>
std::optional<T> next_or_stop(std::mutex& mutex, std::condition_variable& cv, std::deque<T>& queue,
                              const std::atomic<bool>& stopping) {
  std::unique_lock<std::mutex> lock(mutex);
  cv.wait(lock, [&] { return stopping || !queue.empty(); });
  if (stopping) return std::nullopt;
  T item = std::move(queue.front());
  queue.pop_front();
  return item;
}
}  // namespace

void Daemon::worker_loop() {
  while (auto id = next_or_stop(queue_mutex_, queue_cv_, queue_, stopping_)) run_job(*id);
}

void Daemon::heartbeat_loop() {
  while (!stopping_) {
    {
      std::unique_lock<std::mutex> lock(heartbeat_mutex_);
      heartbeat_cv_.wait_for(lock, kHeartbeat, [&] { return stopping_.load(); });
    }
    if (stopping_) return;
    // The heartbeat: a RUNNING job's status at least every second. Under jobs_mutex_, so it never follows the
    // job's final sample.
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    for (auto& [id, a] : active_) {
      if (a->cancelled || a->shutdown) continue;
      JobRecord r;
      {
        std::lock_guard<std::mutex> al(a->mutex);
        r = a->record;
      }
      publish(r);
    }
  }
}

std::shared_ptr<Daemon::Active> Daemon::start_job(const std::string& id) {
  auto a = std::make_shared<Active>();
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  auto rec = store_->get(id);
  if (!rec || idl::is_terminal(rec->state) || stopping_) return nullptr;  // cancelled while queued
  a->record = *rec;
  a->record.attempts = store_->begin_attempt(id);
  a->record.state = idl::JobState::RUNNING;
  a->record.stage = "";
  a->record.fraction = 0.0;
  a->record.message = a->record.attempts > 1 ? "started (attempt " + std::to_string(a->record.attempts) + ")" : "started";
  a->last_publish = std::chrono::steady_clock::now();
  active_[id] = a;
  publish(a->record);
  return a;
}

fs::path Daemon::write_input(const JobRecord& rec) {
  // The input folder is rebuilt from the store on every attempt: the store, not the folder, is the truth.
  const fs::path input = job_dir(rec.job_id) / "input";
  fs::remove_all(input);
  fs::create_directories(input);
  for (const auto& p : store_->parts(rec.job_id))
    write_bytes(input / (p.name + "." + p.format), p.data.data(), p.data.size());
  if (!rec.assembly_json.empty()) write_bytes(input / "assembly.json", rec.assembly_json.data(), rec.assembly_json.size());
  if (!rec.config_json.empty()) write_bytes(input / "config.json", rec.config_json.data(), rec.config_json.size());
  return input;
}

pipeline::PlanOptions Daemon::job_options(const JobRecord& rec) {
  pipeline::PlanRequest request;
  request.unit = rec.unit;
  request.workcell = rec.workcell;
  request.seed = rec.seed;
  request.stages = rec.stages;
  request.max_parts = options_.limits.max_parts;
  pipeline::PlanOptions opt = pipeline::plan_options(request);
  opt.work_dir = job_dir(rec.job_id) / "work";  // kept across attempts: a stage resumes its partial work there
  // Stages finished in an earlier attempt resume from their stored output; a checkpoint that no longer parses
  // is recomputed rather than trusted.
  for (const auto& c : store_->stage_checkpoints(rec.job_id)) {
    try {
      opt.resume[c.stage] = {nlohmann::json::parse(c.output), c.seconds};
    } catch (const std::exception& e) {
      log(rec.job_id + ": ignoring the " + c.stage + " checkpoint (" + e.what() + ")");
    }
  }
  const std::string id = rec.job_id;
  const int attempt = rec.attempts;
  opt.on_stage_done = [this, id, attempt](const std::string& stage, const pipeline::Checkpoint& c) {
    store_->save_stage(id, stage, c.seconds, attempt, c.document.dump());
  };
  return opt;
}

void Daemon::run_job(const std::string& id) {
  const std::shared_ptr<Active> a = start_job(id);
  if (!a) return;
  JobRecord rec = a->record;
  const fs::path out = job_dir(id) / "out";
  pipeline::PlanResult result;
  std::vector<ArtifactRecord> artifacts;
  std::string internal_error;
  try {
    const fs::path input = write_input(rec);
    JobProgress progress(*this, a);
    result = pipeline::run_plan(input, job_options(rec), *executor_, a->token, progress);
    if (result.status != planner::Status::Cancelled) {
      fs::remove_all(out);
      pipeline::write_artifacts(result, out);
      artifacts = list_artifacts(out);
    }
  } catch (const std::exception& e) {
    internal_error = e.what();
  }
  finish_job(*a, rec, result, internal_error, artifacts);
}

void Daemon::finish_job(Active& a, JobRecord rec, const pipeline::PlanResult& result, const std::string& internal_error,
                        const std::vector<ArtifactRecord>& artifacts) {
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  active_.erase(rec.job_id);
  if (a.cancelled) return;  // CANCELLED was committed and published by handle_cancel
  {
    std::lock_guard<std::mutex> al(a.mutex);
    rec.stage = a.record.stage;
  }
  if (internal_error.empty() && a.shutdown && result.status == planner::Status::Cancelled) {
    // Checkpoint: the job stays unfinished in the store and re-runs on the next start.
    rec.state = idl::JobState::QUEUED;
    rec.message = "interrupted by daemon shutdown; resumes on restart";
    store_->update_state(rec);
    publish(rec);
    return;
  }
  rec.fraction = 1.0;
  if (!internal_error.empty()) {
    rec.state = idl::JobState::FAILED;
    rec.reason = "internal";
    rec.error = internal_error;
    rec.message = "internal";
  } else {
    const idl::WireOutcome wire = idl::to_wire(result.status);
    rec.state = wire.state;
    rec.reason = wire.reason;
    rec.error = result.error;
    rec.message = result.status == planner::Status::Succeeded ? "done" : planner::to_string(result.status);
  }
  try {
    store_->finish(rec, stage_seconds(result), artifacts);
  } catch (const std::exception& e) {
    log(rec.job_id + ": cannot commit the result: " + e.what());
    return;
  }
  // Trajectories first: a client that sees the result or SUCCEEDED finds them published.
  if (rec.state == idl::JobState::SUCCEEDED) publish_trajectories(rec.job_id, result);
  publish_result(rec, artifacts);
  publish(rec);
  log(rec.job_id + " " + idl::state_word(rec.state) + (rec.error.empty() ? "" : ": " + rec.error));
  // Hand the job's freed working memory back to the system: the daemon idles between jobs.
  malloc_trim(0);
}

void Daemon::fetch_loop() {
  while (auto next = next_or_stop(fetch_mutex_, fetch_cv_, fetches_, stopping_)) {
    const idl::FetchRequest& f = *next;
    try {
      handle_fetch(f);
    } catch (const std::exception& e) {
      log("fetch " + f.fetch_id() + ": " + e.what());
    }
  }
}

void Daemon::handle_fetch(const idl::FetchRequest& f) {
  auto reply_error = [&](const std::string& msg) {
    idl::ArtifactChunk c;
    c.fetch_id(f.fetch_id());
    c.job_id(f.job_id());
    c.error(msg);
    artifact_writer_->write(&c);
  };
  const auto rec = store_->get(f.job_id());
  if (!rec) return reply_error("unknown job '" + f.job_id() + "'");
  if (!idl::is_terminal(rec->state))
    return reply_error("job " + f.job_id() + " is " + idl::state_word(rec->state) +
                       ": artifacts can be fetched once it has finished");
  const auto files = store_->artifacts(f.job_id());
  if (files.empty()) return reply_error("job " + f.job_id() + " has no artifacts (" + rec->error + ")");
  const fs::path out = job_dir(f.job_id()) / "out";
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto& a = files[i];
    std::ifstream in(out / a.file_name, std::ios::binary);
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() != a.size || idl::sha256_hex(bytes.data(), bytes.size()) != a.sha256)
      return reply_error("artifact " + a.file_name + " of job " + f.job_id() + " changed on disk since the job finished");
    const std::size_t count = std::max<std::size_t>(1, (bytes.size() + kChunkBytes - 1) / kChunkBytes);
    for (std::size_t k = 0; k < count && !stopping_; ++k) {
      idl::ArtifactChunk c;
      c.fetch_id(f.fetch_id());
      c.job_id(f.job_id());
      c.file_name(a.file_name);
      c.file_index(static_cast<std::uint32_t>(i));
      c.file_count(static_cast<std::uint32_t>(files.size()));
      c.index(static_cast<std::uint32_t>(k));
      c.count(static_cast<std::uint32_t>(count));
      c.total_size(a.size);
      c.sha256(a.sha256);
      const std::size_t begin = k * kChunkBytes, end = std::min(bytes.size(), begin + kChunkBytes);
      c.data().assign(bytes.begin() + static_cast<std::ptrdiff_t>(begin), bytes.begin() + static_cast<std::ptrdiff_t>(end));
      if (!artifact_writer_->write(&c)) throw std::runtime_error("artifact writer timed out (reader too slow)");
    }
  }
}

}  // namespace tandem::server
