// Motion planning per shared Fabrica assembly: tasks, RRT-Connect queries and their times, the stage's total time
// beside the paper's Table 1 Motion column, the script's trajectory duration time-optimal and with the per-segment
// trapezoid, and how long a cancellation takes to stop the stage. The upstream stages (precedence, grasps, sequence,
// fixture: the pickup scene) run once through the pipeline and are not timed.
// Usage: build/bin/bench_motion [--repeat N] [--workers K] [--workcell NAME] [--only ASSEMBLY] [--cache DIR]
//        (--cache keeps the upstream stage documents per assembly in DIR and resumes from them)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "paper.h"
#include "tandem/fixture/fixture.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/clock.h"

using namespace tandem::planner;
using Clock = std::chrono::steady_clock;

namespace {

// Cancels the token at the first report of a planned motion, recording when.
class CancelOnPlanning final : public ProgressSink {
 public:
  explicit CancelOnPlanning(CancelToken& c) : cancel_(c) {}
  void progress(const std::string&, double, const std::string& message) override {
    if (!fired_ && message.rfind("planned ", 0) == 0) {
      fired_ = true;
      at_ = Clock::now();
      cancel_.cancel();
    }
  }
  bool fired_ = false;
  Clock::time_point at_;

 private:
  CancelToken& cancel_;
};

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {3, 2});
  std::string workcell_name = "panda", only, cache;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--workcell")) workcell_name = argv[i + 1];
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--cache")) cache = argv[i + 1];
  }
  const auto root = tandem::bench::fabrica_root(argv[0]);
  if (root.empty()) return 77;
  const Workcell workcell = load_workcell(workcell_name);
  ThreadPoolExecutor executor(workers);
  std::printf("command: %s --repeat %d --workers %zu --workcell %s%s%s (%zu threads)\n\n", argv[0], repeat, workers,
              workcell_name.c_str(), cache.empty() ? "" : " --cache ", cache.c_str(), executor.concurrency());
  std::printf(
      "| assembly | status | tasks | RRT queries | mean query s | max query s | seconds (median of %d) | "
      "paper Motion s | trajectory s (time-optimal) | trajectory s (trapezoid) | validity checks | cancel s |\n",
      repeat);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> notes;
  for (const tandem::bench::Paper& paper : tandem::bench::kPaper) {
    if (!only.empty() && only != paper.folder) continue;
    CancelToken cancel;
    NullProgress progress;
    tandem::pipeline::PlanResult run;
    try {
      run = tandem::bench::cached_upstream(root / paper.folder, "fixture", workcell_name, cache,
                                           {"precedence", "grasps", "sequence", "fixture"}, executor);
    } catch (const std::exception& e) {
      std::printf("| %s | upstream failed | – | – | – | – | – | %.1f | – | – | – | – |\n", paper.folder,
                  paper.stage_s("motion"));
      notes.push_back(std::string(paper.folder) + ": skipped: " + std::string(e.what()).substr(0, 160) + "...");
      continue;
    }
    const Assembly& a = *run.assembly();
    const PrecedenceResult& precedence = *run.get<PrecedenceResult>("precedence");
    const GraspResult& grasps = *run.get<GraspResult>("grasps");
    const SequenceResult& seq = *run.get<SequenceResult>("sequence");
    const PickupScene pickup = tandem::fixture::pickup_scene(*run.get<tandem::fixture::FixtureResult>("fixture"));
    MotionOptions options;
    std::vector<double> seconds;
    MotionResult r;
    for (int k = 0; k < repeat; ++k) {
      const auto t0 = Clock::now();
      r = plan_motion(a, precedence, grasps, seq, workcell, pickup, options, executor, cancel, progress);
      seconds.push_back(seconds_since(t0));
    }
    // Cancellation: fired at the first finished motion, measured to the moment the stage has unwound.
    double cancel_s = -1.0;
    {
      CancelToken stop;
      CancelOnPlanning sink(stop);
      try {
        plan_motion(a, precedence, grasps, seq, workcell, pickup, options, executor, stop, sink);
      } catch (const Cancelled&) {
        if (sink.fired_) cancel_s = seconds_since(sink.at_);
      }
    }
    const bool ok = r.status == Status::Succeeded;
    const auto& q = r.query_seconds;
    const double mean = q.empty() ? 0.0 : std::accumulate(q.begin(), q.end(), 0.0) / q.size();
    const double max = q.empty() ? 0.0 : *std::max_element(q.begin(), q.end());
    std::printf("| %s | %s | %zu | %llu | %.3f | %.3f | %.2f | %.1f | %.1f | %.1f | %llu | %s |\n", paper.folder,
                to_string(r.status), r.tasks.size(), static_cast<unsigned long long>(r.counters.queries), mean, max,
                tandem::bench::median(seconds), paper.stage_s("motion"), r.duration_s, r.trapezoid_duration_s,
                static_cast<unsigned long long>(r.counters.validity_checks),
                cancel_s < 0 ? "–" : std::to_string(cancel_s).substr(0, 5).c_str());
    std::fflush(stdout);
    if (!ok) notes.push_back(std::string(paper.folder) + ": " + r.message);
  }
  if (!notes.empty()) std::printf("\n");
  for (const auto& n : notes) std::printf("- %s\n", n.c_str());
  return 0;
}
