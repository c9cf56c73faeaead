#pragma once
// tandem::client — talk to a running tandemd over DDS: submit, status, watch, cancel, list, fetch. The `tandem` CLI
// is a thin layer over it; an MES integration can link it the same way.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "tandem/idl/dds.h"
#include "tandem/idl/tandem.h"

namespace tandem::client {

/// A job's status as the daemon last published it (fraction in [0, 1], times in ns since the Unix epoch).
struct JobInfo {
  std::string job_id, request_id, client_id;
  idl::JobState state = idl::JobState::QUEUED;
  std::string stage, message, reason, error;
  double fraction = 0.0;
  std::uint64_t heartbeat = 0, stamp_ns = 0, created_ns = 0;
  /// Lower-case state word: queued, running, succeeded, failed, cancelled.
  std::string state_word() const;
  bool terminal() const;
  /// The plan outcome of a finished job (the pipeline's Status); nullopt while it runs or when it ended before
  /// planning (a refused request, an internal error).
  std::optional<planner::Status> outcome() const { return idl::outcome_of(state, reason); }
};

/// What a submission asks for besides the meshes.
struct SubmitOptions {
  std::string unit;               ///< "", mm, cm or m ("" = assembly.json / config.json, else cm)
  std::string workcell = "panda";
  std::uint64_t seed = 0;
  std::string stages;             ///< stop after this stage ("" = every stage)
  bool repair = false;            ///< sent as "repair": true inside assembly.json (the request has no field of its own)
  /// Options for stages, {stage: {key: value}} (the CLI's `--option STAGE.KEY=VALUE`): sent inside assembly.json's
  /// "stage_options", over what the file says; the daemon's pipeline checks them.
  nlohmann::json stage_options = nlohmann::json::object();
};

/// One artifact file written by fetch (size in bytes, lower-case hex SHA-256, verified).
struct FetchedFile {
  std::string file_name;
  std::uint64_t size = 0;
  std::string sha256;
};

/// Every client-side failure (no daemon, timeout, unreadable folder, checksum mismatch); what() is one line.
struct ClientError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Builds a request from an assembly folder (every mesh and STEP file, part name = file stem) or from one STEP file,
/// plus the assembly.json and config.json of that folder when present; a fresh random request_id. With
/// `options.repair`, assembly.json is sent with "repair": true added (created when there is none).
idl::JobRequest make_request(const std::filesystem::path& dir, const SubmitOptions& options,
                             const std::string& client_id);

/// A connection to the daemons of one DDS domain.
class Client {
 public:
  /// Connection settings; domain -1 = $TANDEM_DOMAIN else 0, empty profile = the shipped one.
  struct Settings {
    int domain = -1;
    std::string profile_file;
    std::string participant_profile = "tandem_participant";
    std::string client_id;  ///< "" = user@host:pid
    /// DDS Security folder made by scripts/make-certs.sh ("" = no security); the client uses security_dir/identity.
    std::filesystem::path security_dir;
    std::string identity = "client";
    std::chrono::milliseconds discovery_timeout{10000};
  };

  explicit Client(Settings settings);
  Client();
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const std::string& client_id() const;
  int domain() const;

  /// Sends a request and waits for the daemon's first status of it: QUEUED, or FAILED when refused.
  JobInfo submit(const idl::JobRequest& request, std::chrono::milliseconds timeout = std::chrono::seconds(30));
  /// The job's current status; throws ClientError when no daemon knows the job (the retained history went quiet
  /// without it, or `timeout` passed).
  JobInfo status(const std::string& job_id, std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// Calls on_update with every new status sample until the job has finished; returns the final status.
  JobInfo watch(const std::string& job_id, const std::function<void(const JobInfo&)>& on_update,
                std::chrono::milliseconds timeout = std::chrono::hours(24));
  /// Asks the daemon to cancel the job and waits for its final status (CANCELLED unless it had finished).
  JobInfo cancel(const std::string& job_id, std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// Every job the daemons know, oldest first (waits until no new status arrived for `quiet`).
  std::vector<JobInfo> list(std::chrono::milliseconds quiet = std::chrono::milliseconds(1500));
  /// Fetches every artifact of a finished job into `out_dir`, verifying each file's size and SHA-256.
  std::vector<FetchedFile> fetch(const std::string& job_id, const std::filesystem::path& out_dir,
                                 std::chrono::milliseconds timeout = std::chrono::seconds(60));

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tandem::client
