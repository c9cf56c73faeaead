// Sequence planning per shared Fabrica assembly: the optimal and random objectives beside the paper's Table 2, the
// sequence time beside Table 1's "Seq" column, and the size of the search. Grasp planning is not timed.
// Usage: build/bin/bench_sequence [--repeat N] [--workers K] [--workcell NAME] [--only ASSEMBLY] [--samples N]
//        [--cache DIR]   (--cache keeps precedence.json and grasps.json per assembly in DIR and reuses them)
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "tandem/planner/assembly.h"
#include "tandem/planner/grasps.h"
#include "tandem/planner/precedence.h"
#include "tandem/planner/sequence.h"

using namespace tandem::planner;

namespace {

/// Paper values: Table 2 (optimal / random f1..f4, f3 in cm) and Table 1's Seq seconds.
struct Paper {
  const char* name;
  double f[4][2];
  double seconds;
};

struct Inputs {
  PrecedenceResult precedence;
  GraspResult grasps;
};

// Precedence and grasps for one assembly, from the cache folder when it has them.
Inputs inputs(const Assembly& a, const Workcell& w, const std::string& name, const std::string& cache,
              Executor& executor) {
  CancelToken cancel;
  NullProgress progress;
  const std::filesystem::path pfile = std::filesystem::path(cache) / (name + ".precedence.json");
  const std::filesystem::path gfile = std::filesystem::path(cache) / (name + "." + w.name + ".grasps.json");
  Inputs in;
  if (!cache.empty() && std::filesystem::exists(pfile) && std::filesystem::exists(gfile)) {
    in.precedence = precedence_from_json(nlohmann::json::parse(std::ifstream(pfile)), a);
    in.grasps = grasps_from_json(nlohmann::json::parse(std::ifstream(gfile)), a);
    return in;
  }
  in.precedence = plan_precedence(a, {}, executor, cancel, progress);
  in.grasps = plan_grasps(a, in.precedence, w, {}, executor, cancel, progress);
  if (!cache.empty()) {
    std::filesystem::create_directories(cache);
    std::ofstream(pfile) << precedence_json(in.precedence).dump();
    std::ofstream(gfile) << grasps_json(in.grasps).dump();
  }
  return in;
}

std::string pair_text(double opt, double rnd, const char* fmt) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, opt, rnd);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {3, 2});
  std::string workcell_name = "panda", only, cache;
  std::size_t samples = 100;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--workcell")) workcell_name = argv[i + 1];
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--cache")) cache = argv[i + 1];
    if (!std::strcmp(argv[i], "--samples")) samples = std::strtoul(argv[i + 1], nullptr, 10);
  }
  const auto root = tandem::bench::fabrica_root(argv[0]);
  if (root.empty()) return 77;
  const Workcell workcell = load_workcell(workcell_name);
  ThreadPoolExecutor executor(workers);
  std::printf("command: %s --repeat %d --workers %zu --workcell %s --samples %zu%s%s (%zu threads)\n\n", argv[0],
              repeat, workers, workcell_name.c_str(), samples, cache.empty() ? "" : " --cache ", cache.c_str(),
              executor.concurrency());
  std::printf(
      "Objectives as optimal / random (random: mean of %zu sampled feasible sequences); f3 in cm. "
      "Paper: Table 2 and Table 1 (Seq).\n\n",
      samples);
  std::printf(
      "| assembly | status | f1 ↑ | paper f1 | f2 ↓ | paper f2 | f3 ↓ (cm) | paper f3 | f4 ↑ | paper f4 | "
      "seconds (median of %d) | paper Seq s | part states move/hold | grasp nodes move/hold | edges | "
      "valid checks | part sequences | grasp sequences | baseline draws |\n",
      repeat);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  const Paper rows[] = {{"beam", {{4, 0.88}, {4, 0.88}, {0.48, 0.39}, {119.8, 6.8}}, 0.2},
                        {"car", {{4, 1.72}, {1, 1.64}, {0.21, 0.94}, {140.6, 35.2}}, 0.9},
                        {"cooling_manifold", {{6, 2.62}, {1, 2.17}, {0.18, 0.69}, {12.5, 18.7}}, 5.2},
                        {"gamepad", {{5, 1.76}, {1, 1.56}, {1.40, 0.63}, {428.6, 52.1}}, 4.5},
                        {"plumbers_block", {{4, 1.27}, {2, 1.79}, {0.18, 0.33}, {293.0, 93.4}}, 12.6}};
  std::vector<std::string> notes;
  for (const Paper& paper : rows) {
    if (!only.empty() && only != paper.name) continue;
    CancelToken cancel;
    NullProgress progress;
    const Assembly a = load_assembly(root / paper.name, {}, executor, cancel);
    const Inputs in = inputs(a, workcell, paper.name, cache, executor);
    SequenceOptions options;
    options.random_samples = samples;
    std::vector<double> seconds;
    SequenceResult r;
    for (int k = 0; k < repeat; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      r = plan_sequence(a, in.precedence, in.grasps, workcell, options, executor, cancel, progress);
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    const Objective& o = r.objective;
    const BaselineObjective b = r.random_baseline.value_or(BaselineObjective{});
    const bool ok = r.status == "succeeded";
    const double opt[4] = {double(o.f1), double(o.f2), o.f3_m * 100.0, o.f4};
    const double rnd[4] = {b.f1, b.f2, b.f3_m * 100.0, b.f4};
    const char* fmt[4] = {"%.0f / %.2f", "%.0f / %.2f", "%.2f / %.2f", "%.1f / %.1f"};
    std::string cells[4], paper_cells[4];
    for (int f = 0; f < 4; ++f) {
      cells[f] = ok ? pair_text(opt[f], rnd[f], fmt[f]) : "–";
      paper_cells[f] = pair_text(paper.f[f][0], paper.f[f][1], f < 2 ? "%.0f / %.2f" : fmt[f]);
    }
    const SequenceCounters& c = r.counters;
    std::printf(
        "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.3f | %.1f | %llu/%llu | %llu/%llu | %llu | %llu | "
        "%.4g | %.4g | %zu |\n",
        paper.name, r.status.c_str(), cells[0].c_str(), paper_cells[0].c_str(), cells[1].c_str(),
        paper_cells[1].c_str(), cells[2].c_str(), paper_cells[2].c_str(), cells[3].c_str(), paper_cells[3].c_str(),
        tandem::bench::median(seconds), paper.seconds, static_cast<unsigned long long>(c.move_states),
        static_cast<unsigned long long>(c.hold_states), static_cast<unsigned long long>(c.move_nodes),
        static_cast<unsigned long long>(c.hold_nodes), static_cast<unsigned long long>(c.edges),
        static_cast<unsigned long long>(c.valid_checks), c.part_sequences, c.grasp_sequences, b.draws);
    std::fflush(stdout);
    if (!ok)
      notes.push_back(std::string(paper.name) + ": " + r.message);
    else if (b.samples < samples)
      notes.push_back(std::string(paper.name) + ": random baseline has " + std::to_string(b.samples) + " of " +
                      std::to_string(samples) + " samples after " + std::to_string(b.draws) + " draws");
  }
  if (!notes.empty()) std::printf("\n");
  for (const auto& n : notes) std::printf("- %s\n", n.c_str());
  return 0;
}
