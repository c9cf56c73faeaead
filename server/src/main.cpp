// tandemd — the tandem planning daemon (DESIGN.md "Command-line contract"). SIGTERM / SIGINT drain and exit 0.
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdlib>
#include <malloc.h>
#include <cstdio>
#include <pthread.h>

#include "daemon.h"

int main(int argc, char** argv) {
  CLI::App app{"tandemd: the tandem planning daemon (Fast DDS service with a durable SQLite job store)"};
  tandem::server::DaemonOptions opt;
  int domain = -1;
  std::string data_dir;
  app.add_option("--data-dir", data_dir, "Folder of the job store (jobs.db) and the per-job input/ and out/ folders")
      ->required();
  app.add_option("--domain", domain, "DDS domain id (default: $TANDEM_DOMAIN, else 0)");
  app.add_option("--workers", opt.workers, "Jobs run at once (their stages share one thread pool)")->capture_default_str();
  app.add_option("--profile", opt.profile_file,
                 "Fast DDS XML profile file (default: $TANDEM_DDS_PROFILE, else server/tandem_dds_profiles.xml)");
  app.add_option("--participant-profile", opt.participant_profile,
                 "Participant profile in that file (tandem_participant = SHM + UDP loopback, tandem_participant_udp)")
      ->capture_default_str();
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "Turn on DDS Security with the files of DIR (made by scripts/make-certs.sh DIR): identity DIR/daemon; "
                 "only authenticated clients allowed by their permissions can talk to the daemon");
  app.add_option("--max-parts", opt.limits.max_parts, "Refuse requests with more parts")->capture_default_str();
  app.add_option("--max-part-bytes", opt.limits.max_part_bytes, "Refuse a part mesh larger than this")
      ->capture_default_str();
  app.add_option("--max-request-bytes", opt.limits.max_request_bytes, "Refuse requests with more mesh bytes in all")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; every usage error exits 2, the code the command-line contract promises (not CLI11's own).
    return app.exit(e) == 0 ? 0 : 2;
  }

  // A long-lived daemon: glibc gives every planning thread its own malloc arena, and each keeps the pages of the
  // largest job it ran. Two arenas bound that retention (measured with bench_service). A fixed mmap threshold keeps
  // large buffers (meshes, JSON documents, artifact chunks) out of the heap, so they go back to the system when
  // freed; glibc's default threshold grows after the first large free and then keeps such blocks in the arenas.
  mallopt(M_ARENA_MAX, 2);
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);

  // Block the stop signals before any thread exists, so only sigwait below ever sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  try {
    opt.data_dir = data_dir;
    opt.domain = tandem::idl::resolve_domain(domain);
    opt.profile_file = tandem::idl::resolve_profile_file(opt.profile_file);
    if (!security_dir.empty()) opt.security = {security_dir, "daemon"};
    if (const char* pause = std::getenv("TANDEM_TEST_PAUSE_STAGE")) {
      const std::string v = pause;
      const auto colon = v.find(':');
      char* end = nullptr;
      const double seconds = colon == std::string::npos ? -1 : std::strtod(v.c_str() + colon + 1, &end);
      if (colon == std::string::npos || seconds < 0 || (end && *end)) {
        std::fprintf(stderr, "tandemd: TANDEM_TEST_PAUSE_STAGE: expected stage:seconds (e.g. sequence:3), got '%s'\n",
                     pause);
        return 2;
      }
      opt.pause_stage = v.substr(0, colon);
      opt.pause_seconds = seconds;
      std::fprintf(stderr, "tandemd: test hook: jobs pause %.1f s entering stage %s\n", seconds, opt.pause_stage.c_str());
    }
    tandem::server::Daemon daemon(opt);
    daemon.start();
    int sig = 0;
    sigwait(&stop_signals, &sig);
    std::fprintf(stderr, "tandemd: signal %d: stopping\n", sig);
    daemon.stop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandemd: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
