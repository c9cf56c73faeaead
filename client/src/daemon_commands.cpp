#include "daemon_commands.h"

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "part_table.h"
#include "progress.h"
#include "tandem/client/client.h"
#include "tandem/pipeline/pipeline.h"

namespace tandem::client {

struct DaemonCommands::Options {
  CLI::App *submit = nullptr, *status = nullptr, *watch = nullptr, *cancel = nullptr, *list = nullptr,
           *fetch = nullptr;
  int domain = -1;
  std::string profile;
  std::string security, identity = "client";
  std::string dir, out, job;
  SubmitOptions submit_options;
  std::vector<std::string> stage_options;  // --option STAGE.KEY=VALUE
  bool wait = false;
};

namespace {

void add_connection(CLI::App* cmd, int& domain, std::string& profile, std::string& security, std::string& identity) {
  cmd->add_option("--domain", domain, "DDS domain id of the daemon (default: $TANDEM_DOMAIN, else 0)");
  cmd->add_option("--profile", profile, "Fast DDS XML profile file (default: $TANDEM_DDS_PROFILE, else the shipped one)");
  cmd->add_option("--security", security,
                  "DDS Security folder made by scripts/make-certs.sh (needed when tandemd runs with --security)");
  cmd->add_option("--identity", identity, "With --security: the identity subfolder to use (client, readonly, ...)")
      ->capture_default_str();
}

/// Feeds status samples into the terminal progress bar (plain lines when stderr is not a terminal).
void show(TerminalProgress& bar, const JobInfo& j) {
  if (j.state == idl::JobState::RUNNING && !j.stage.empty()) bar.progress(j.stage, j.fraction, j.message);
}

int report_final(const JobInfo& j) {
  if (j.state == idl::JobState::SUCCEEDED) {
    std::printf("job %s succeeded\n", j.job_id.c_str());
    return 0;
  }
  // An infeasible plan says so rather than "failed: infeasible"; refusals and internal errors keep their reason.
  const auto outcome = j.outcome();
  if (outcome && *outcome != planner::Status::Failed)
    std::fprintf(stderr, "tandem: job %s %s: %s\n", j.job_id.c_str(), planner::to_string(*outcome), j.error.c_str());
  else
    std::fprintf(stderr, "tandem: job %s %s: %s%s\n", j.job_id.c_str(), j.state_word().c_str(),
                 j.reason.empty() ? "" : (j.reason + ": ").c_str(), j.error.c_str());
  return 1;
}

std::string local_time(std::uint64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / 1000000000ull);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return buf;
}

}  // namespace

DaemonCommands::DaemonCommands(CLI::App& app) : o_(std::make_unique<Options>()) {
  Options& o = *o_;
  o.submit = app.add_subcommand("submit", "Send an assembly to a running tandemd; prints the job id");
  o.submit->add_option("ASSEMBLY", o.dir, "Folder with one mesh or STEP file per part, or one STEP assembly file")
      ->required();
  o.submit->add_option("--unit", o.submit_options.unit, "Unit of the mesh files: mm, cm or m");
  o.submit->add_option("--workcell", o.submit_options.workcell, "Workcell name (panda, panda_urdf, ur5e, xarm7)")
      ->capture_default_str();
  o.submit->add_option("--seed", o.submit_options.seed, "Seed of every random choice")->capture_default_str();
  o.submit->add_option("--stages", o.submit_options.stages, "Stop after this stage");
  o.submit->add_flag("--repair", o.submit_options.repair,
                     "Repair the meshes before validation (sent as \"repair\": true in assembly.json)");
  o.submit->add_option("--option", o.stage_options,
                       "STAGE.KEY=VALUE: an option for a stage, sent in assembly.json's stage_options (repeatable)");
  o.submit->add_flag("--wait", o.wait, "Follow the progress until the job finishes (and fetch into --out)");
  o.submit->add_option("--out", o.out, "With --wait: fetch the artifacts into this folder");
  o.status = app.add_subcommand("status", "Print a job's state word (queued, running, succeeded, failed, cancelled)");
  o.watch = app.add_subcommand("watch", "Follow a job's progress until it finishes");
  o.cancel = app.add_subcommand("cancel", "Cancel a queued or running job");
  o.fetch = app.add_subcommand("fetch", "Fetch a finished job's artifacts (SHA-256 verified)");
  for (CLI::App* cmd : {o.status, o.watch, o.cancel, o.fetch}) cmd->add_option("JOB", o.job, "Job id")->required();
  o.fetch->add_option("--out", o.out, "Folder to write the artifacts into")->required();
  o.list = app.add_subcommand("list", "List the jobs the daemon knows, oldest first");
  for (CLI::App* cmd : {o.submit, o.status, o.watch, o.cancel, o.list, o.fetch})
    add_connection(cmd, o.domain, o.profile, o.security, o.identity);
}

DaemonCommands::~DaemonCommands() = default;

bool DaemonCommands::parsed() const {
  for (CLI::App* cmd : {o_->submit, o_->status, o_->watch, o_->cancel, o_->list, o_->fetch})
    if (cmd->parsed()) return true;
  return false;
}

int DaemonCommands::run() {
  Options& o = *o_;
  try {
    Client::Settings settings;
    settings.domain = o.domain;
    settings.profile_file = o.profile;
    settings.security_dir = o.security;
    settings.identity = o.identity;
    Client client(settings);
    if (o.submit->parsed()) {
      if (!o.out.empty() && !o.wait) throw ClientError("--out needs --wait (or use `tandem fetch JOB --out DIR`)");
      for (const std::string& option : o.stage_options)
        pipeline::parse_stage_option(option, o.submit_options.stage_options);
      const JobInfo first = client.submit(make_request(o.dir, o.submit_options, client.client_id()));
      if (!o.wait) {
        if (first.state == idl::JobState::FAILED) return report_final(first);
        std::printf("submitted job %s\n", first.job_id.c_str());
        return 0;
      }
      std::fprintf(stderr, "submitted job %s\n", first.job_id.c_str());
      TerminalProgress bar;
      const JobInfo last = client.watch(first.job_id, [&](const JobInfo& j) { show(bar, j); });
      const int code = report_final(last);
      if (!o.out.empty() && last.state != idl::JobState::CANCELLED) {
        for (const auto& f : client.fetch(last.job_id, o.out))
          std::printf("fetched %s (%llu bytes, sha256 %s)\n", f.file_name.c_str(),
                      static_cast<unsigned long long>(f.size), f.sha256.c_str());
        if (last.state == idl::JobState::SUCCEEDED) print_results(o.out);
      }
      return code;
    }
    if (o.status->parsed()) {
      const JobInfo j = client.status(o.job);
      std::printf("%s\n", j.state_word().c_str());
      return 0;
    }
    if (o.watch->parsed()) {
      TerminalProgress bar(stdout);
      return report_final(client.watch(o.job, [&](const JobInfo& j) { show(bar, j); }));
    }
    if (o.cancel->parsed()) {
      const JobInfo j = client.cancel(o.job);
      std::printf("job %s %s\n", j.job_id.c_str(), j.state_word().c_str());
      return j.state == idl::JobState::CANCELLED ? 0 : 1;
    }
    if (o.list->parsed()) {
      std::printf("%-20s %-10s %-11s %-20s %s\n", "job", "state", "stage", "created", "client / error");
      for (const JobInfo& j : client.list())
        std::printf("%-20s %-10s %-11s %-20s %s\n", j.job_id.c_str(), j.state_word().c_str(), j.stage.c_str(),
                    local_time(j.created_ns).c_str(), j.error.empty() ? j.client_id.c_str() : j.error.c_str());
      return 0;
    }
    if (o.fetch->parsed()) {
      for (const auto& f : client.fetch(o.job, o.out))
        std::printf("fetched %s (%llu bytes, sha256 %s)\n", f.file_name.c_str(), static_cast<unsigned long long>(f.size),
                    f.sha256.c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandem: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace tandem::client
