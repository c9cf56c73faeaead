// Sequence planning per shared Fabrica assembly: the optimal and random objectives beside the paper's Table 2, the
// sequence time beside Table 1's "Seq" column, and the size of the search, per workcell and job seed. Grasp planning
// is not timed. "meets" says whether f1 ≥ the paper's optimal f1 and f2 ≤ its optimal f2.
// Usage: build/bin/bench_sequence [--repeat N] [--workers K] [--workcell NAME[,NAME...]] [--seeds S[,S...]]
//        [--only ASSEMBLY] [--samples N] [--max-grasps N] [--cache DIR]
//        (--cache keeps precedence.json and grasps.json per assembly, workcell and seed in DIR and reuses them)
// The issue-11 table: build/bin/bench_sequence --repeat 1 --workcell panda,panda_urdf --seeds 0,1,2 --cache DIR
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "paper.h"
#include "tandem/planner/format.h"
#include "tandem/planner/sequence.h"

using namespace tandem::planner;

namespace {

std::string pair_text(double opt, double rnd, const char* fmt) { return tandem::planner::format(fmt, opt, rnd); }

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {3, 2});
  std::string workcells = "panda", seeds = "0", only, cache;
  std::size_t samples = 100, max_grasps = GraspOptions{}.max_grasps;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--workcell")) workcells = argv[i + 1];
    if (!std::strcmp(argv[i], "--seeds")) seeds = argv[i + 1];
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--cache")) cache = argv[i + 1];
    if (!std::strcmp(argv[i], "--samples")) samples = std::strtoul(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--max-grasps")) max_grasps = std::strtoul(argv[i + 1], nullptr, 10);
  }
  if (max_grasps != GraspOptions{}.max_grasps && !cache.empty()) {
    std::fprintf(stderr, "bench_sequence: --max-grasps changes the grasps, which --cache would reuse: use one\n");
    return 2;
  }
  const auto root = tandem::bench::fabrica_root(argv[0]);
  if (root.empty()) return 77;
  ThreadPoolExecutor executor(workers);
  std::printf(
      "command: %s --repeat %d --workers %zu --workcell %s --seeds %s --samples %zu --max-grasps %zu%s%s (%zu "
      "threads)\n\n",
      argv[0], repeat, workers, workcells.c_str(), seeds.c_str(), samples, max_grasps, cache.empty() ? "" : " --cache ",
      cache.c_str(), executor.concurrency());
  std::printf(
      "Objectives as optimal / random (random: mean of %zu sampled feasible sequences); f3 in cm. "
      "Paper: Table 2 and Table 1 (Seq). meets: f1 ≥ paper f1 and f2 ≤ paper f2 (optimal).\n\n",
      samples);
  std::printf(
      "| assembly | workcell | seed | status | meets | f1 ↑ | paper f1 | f2 ↓ | paper f2 | f3 ↓ (cm) | paper f3 | f4 ↑ "
      "| "
      "paper f4 | seconds (median of %d) | paper Seq s | part states move/hold | grasp nodes move/hold | edges | "
      "valid checks | part sequences | grasp sequences | baseline draws |\n",
      repeat);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> notes;
  std::map<std::string, std::pair<int, int>> met;  // workcell → (rows meeting the paper, rows)
  for (const std::string& workcell_name : split(workcells))
    for (const std::string& seed_text : split(seeds))
      for (const tandem::bench::Paper& paper : tandem::bench::kPaper) {
        if (!only.empty() && only != paper.folder) continue;
        const std::uint64_t seed = std::strtoull(seed_text.c_str(), nullptr, 10);
        tandem::pipeline::StageOptions options;
        SequenceOptions sequence;
        sequence.random_samples = samples;
        options.set(sequence);
        GraspOptions grasps;
        grasps.max_grasps = max_grasps;
        options.set(grasps);
        tandem::pipeline::PlanResult in = tandem::bench::cached_upstream(
            root / paper.folder, "grasps", workcell_name, cache, {"precedence", "grasps"}, executor, options, seed);
        const double seconds = tandem::bench::time_stage("sequence", *in.context, repeat);
        const SequenceResult& r = in.context->get<SequenceResult>("sequence");
        const Objective& o = r.objective;
        const BaselineObjective b = r.random_baseline.value_or(BaselineObjective{});
        const bool ok = r.status == Status::Succeeded;
        const bool meets = ok && o.f1 >= paper.f[0][0] && o.f2 <= paper.f[1][0];
        met[workcell_name].first += meets;
        ++met[workcell_name].second;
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
            "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.3f | %.1f | %llu/%llu | %llu/%llu | "
            "%llu | %llu | %.4g | %.4g | %zu |\n",
            paper.folder, workcell_name.c_str(), seed_text.c_str(), to_string(r.status), meets ? "yes" : "**no**",
            cells[0].c_str(), paper_cells[0].c_str(), cells[1].c_str(), paper_cells[1].c_str(), cells[2].c_str(),
            paper_cells[2].c_str(), cells[3].c_str(), paper_cells[3].c_str(), seconds, paper.stage_s("sequence"),
            static_cast<unsigned long long>(c.move_states), static_cast<unsigned long long>(c.hold_states),
            static_cast<unsigned long long>(c.move_nodes), static_cast<unsigned long long>(c.hold_nodes),
            static_cast<unsigned long long>(c.edges), static_cast<unsigned long long>(c.valid_checks), c.part_sequences,
            c.grasp_sequences, b.draws);
        std::fflush(stdout);
        const std::string row = std::string(paper.folder) + " (" + workcell_name + ", seed " + seed_text + ")";
        if (!ok)
          notes.push_back(row + ": " + r.message);
        else if (b.samples < samples)
          notes.push_back(row + ": random baseline has " + std::to_string(b.samples) + " of " +
                          std::to_string(samples) + " samples after " + std::to_string(b.draws) + " draws");
      }
  std::printf("\n");
  for (const auto& [w, m] : met) std::printf("- %s: %d of %d rows meet the paper\n", w.c_str(), m.first, m.second);
  for (const auto& n : notes) std::printf("- %s\n", n.c_str());
  return 0;
}
