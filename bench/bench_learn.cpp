// Table 3 of the paper with tandem's learned policies: per shared Fabrica assembly (Panda workcell), open loop, the
// untrained exploration (residuals from N(0, 1): what training starts from), an assembly specialist trained here with the reference's PPO settings (docs/learning.md), and the generalist (the
// shipped one, learn/policies/generalist, or --generalist DIR), each evaluated on 1024 trials beside the paper's
// rows; the specialist's training wall time and the env-steps it took to reach its plateau. Training takes hours on
// two cores: every specialist keeps its checkpoint in --out, so the same command, killed and run again, goes on
// where it was, and a finished specialist is only evaluated.
// Usage: build/bin/bench_learn --out DIR [--workers K] [--cache DIR] [--only ASSEMBLY] [--steps N] [--envs N]
//        [--trials N] [--seed S] [--socket predecessor|subassembly] [--generalist DIR] [--no-specialists]
//        (--no-specialists: open loop, untrained and generalist only, the specialist columns blank)
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_common.h"
#include "tandem/learn/policy.h"
#include "tandem/pipeline/insertion.h"
#include "tandem/planner/format.h"

using namespace tandem;
namespace fs = std::filesystem;

namespace {

struct Paper {
  const char* name;
  double open_loop, specialist, generalist;  // % of successful steps, Table 3
};
const Paper kPaper[] = {{"beam", 21.48, 99.12, 98.83},
                        {"plumbers_block", 24.22, 97.46, 81.64},
                        {"car", 2.34, 70.12, 60.55},
                        {"gamepad", 2.34, 88.87, 71.48},
                        {"cooling_manifold", 3.91, 95.02, 89.06}};

// The env-steps after which the success rate (over windows of at least 1024 episodes) first reaches 95 % of its
// final window's: where the curve flattens.
std::uint64_t plateau_steps(const std::vector<learn::TrainRecord>& log) {
  std::vector<std::pair<std::uint64_t, double>> windows;
  std::uint64_t episodes = 0;
  double successes = 0;
  for (const auto& r : log) {
    episodes += r.episodes;
    successes += r.success_rate * static_cast<double>(r.episodes);
    if (episodes >= 1024) {
      windows.emplace_back(r.steps, successes / static_cast<double>(episodes));
      episodes = 0;
      successes = 0;
    }
  }
  if (windows.empty()) return 0;
  const double final_rate = windows.back().second;
  for (const auto& [steps, rate] : windows)
    if (rate >= 0.95 * final_rate) return steps;
  return windows.back().first;
}

// The success rate (%) of `policy` ("openloop" or a policy folder) over the plan's insertion steps, and their number.
std::pair<double, std::size_t> evaluate(const pipeline::PlanResult& plan, const std::string& policy, std::size_t trials, std::uint64_t seed,
                sim::SocketMode socket, planner::Executor& executor) {
  pipeline::InsertionRequest request;
  request.policy = policy;
  request.trials = trials;
  request.seed = seed;
  request.socket = socket;
  planner::CancelToken cancel;
  planner::NullProgress quiet;
  const nlohmann::json doc = pipeline::evaluate_plan_insertions(plan, request, executor, cancel, quiet);
  return {100 * doc.at("evaluations")[0].at("rate").get<double>(), doc.at("tasks").size()};
}

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = bench::parse_args(argc, argv, {1, 2});
  (void)repeat;
  std::string out, cache, only, generalist = learn::shipped_generalist().string(), socket_name = "predecessor";
  std::uint64_t steps = learn::TrainOptions{}.steps, seed = 42;
  std::size_t envs = learn::PpoSettings{}.envs, trials = 1024;
  bool train_specialists = true;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--no-specialists")) train_specialists = false;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    if (!std::strcmp(argv[i], "--cache")) cache = argv[i + 1];
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--generalist")) generalist = argv[i + 1];
    if (!std::strcmp(argv[i], "--socket")) socket_name = argv[i + 1];
    if (!std::strcmp(argv[i], "--steps")) steps = std::strtoull(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--envs")) envs = std::strtoul(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--trials")) trials = std::strtoul(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
  }
  if (out.empty()) {
    std::fprintf(stderr, "bench_learn: --out DIR names where the specialists and their checkpoints are kept\n");
    return 2;
  }
  const fs::path root = bench::fabrica_root(argv[0]);
  if (root.empty()) return 77;
  const sim::SocketMode socket = sim::parse_socket_mode(socket_name, "--socket");
  const bool have_generalist = fs::exists(fs::path(generalist) / "policy.pt");
  planner::ThreadPoolExecutor executor(workers);
  const std::string command =
      planner::format("%s --out %s --workers %zu%s%s --steps %llu --envs %zu --trials %zu --seed %llu --socket %s%s",
                      argv[0], out.c_str(), workers, cache.empty() ? "" : " --cache ", cache.c_str(),
                      static_cast<unsigned long long>(steps), envs, trials, static_cast<unsigned long long>(seed),
                      socket_name.c_str(), train_specialists ? "" : " --no-specialists");
  std::printf("command: %s\ngeneralist: %s\n\n", command.c_str(),
              have_generalist ? generalist.c_str() : "none (no policy.pt there): its column is blank");
  std::printf(
      "| assembly | steps | open loop %% (paper) | untrained N(0, 1) %% | specialist %% (paper) | generalist %% (paper) "
      "| specialist env-steps | plateau env-steps | training s |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const Paper& paper : kPaper) {
    if (!only.empty() && only != paper.name) continue;
    try {
      const pipeline::PlanResult upstream = bench::cached_upstream(
          root / paper.name, "motion", "panda", cache, {"precedence", "grasps", "sequence", "fixture", "motion"},
          executor);
      // The plan as a folder, so the specialist trains exactly as `tandem train` would on it.
      const fs::path plan_dir = fs::path(out) / paper.name / "plan";
      pipeline::write_artifacts(upstream, plan_dir);
      const pipeline::PlanResult plan = pipeline::read_plan(plan_dir, {}, executor);
      if (!plan.context) throw std::runtime_error(plan.error);
      pipeline::TrainRequest train;
      train.plans = {plan_dir};
      train.out = fs::path(out) / paper.name / "specialist";
      train.name = std::string(paper.name) + "-specialist";
      train.command = command + " (" + paper.name + ")";
      train.socket = socket;
      train.ppo.envs = envs;
      train.train.steps = steps;
      train.train.seed = seed;
      planner::CancelToken cancel;
      const auto log = train_specialists ? pipeline::train_insertion_policy(train, executor, cancel, nullptr)
                                         : std::vector<learn::TrainRecord>{};
      const auto [open_loop, steps_in_plan] = evaluate(plan, "openloop", trials, seed, socket, executor);
      const double untrained = evaluate(plan, "gaussian", trials, seed, socket, executor).first;
      const std::string specialist =
          train_specialists ? planner::format("%.2f", evaluate(plan, train.out.string(), trials, seed, socket,
                                                               executor).first)
                            : "";
      const std::string general =
          have_generalist ? planner::format("%.2f", evaluate(plan, generalist, trials, seed, socket, executor).first)
                          : "";
      std::printf("| %s | %zu | %.2f (%.2f) | %.2f | %s (%.2f) | %s (%.2f) | %llu | %llu | %.0f |\n", paper.name,
                  steps_in_plan, open_loop, paper.open_loop, untrained, specialist.c_str(), paper.specialist, general.c_str(),
                  paper.generalist, static_cast<unsigned long long>(log.empty() ? 0 : log.back().steps),
                  static_cast<unsigned long long>(plateau_steps(log)), log.empty() ? 0.0 : log.back().seconds);
    } catch (const std::exception& e) {
      std::printf("| %s | failed: %s |\n", paper.name, std::string(e.what()).substr(0, 200).c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}
