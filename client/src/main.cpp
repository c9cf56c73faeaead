// tandem — command-line client. See README.md "Command line" for the contract. `plan`, `example` and `view` run
// in-process; submit, status, watch, cancel, list and fetch talk to tandemd (daemon_commands.cpp).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "daemon_commands.h"
#include "part_table.h"
#include "progress.h"
#include "tandem/fixture/export.h"
#include "tandem/planner/error.h"
#include "tandem/planner/format.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/pipeline/insertion.h"
#include "tandem/pipeline/pipeline.h"
#include "view/view.h"

namespace {
using namespace tandem::planner;
using namespace tandem::pipeline;

int run_plan_command(const std::string& dir, const std::string& out, const PlanRequest& request, std::size_t workers) {
  PlanOptions opt = plan_options(request);
  opt.work_dir = std::filesystem::path(out) / ".work";  // a stage's partial work: the same command resumes it
  ThreadPoolExecutor executor(workers);
  CancelToken cancel;
  tandem::client::TerminalProgress progress;
  const PlanResult result = run_plan(dir, opt, executor, cancel, progress);
  write_artifacts(result, out);
  for (const auto& w : result.warnings) std::fprintf(stderr, "tandem: warning: %s\n", w.c_str());
  if (result.status != Status::Succeeded) {
    std::fprintf(stderr, "tandem: %s: %s\n", to_string(result.status), result.error.c_str());
    return 1;
  }
  tandem::client::print_results(out);
  std::printf("wrote %s/report.json\n", out.c_str());
  return 0;
}

// `tandem evaluate`: the insertion steps of a plan folder simulated with socket noise; insertion.json beside them.
int run_evaluate_command(const std::string& out, const PlanFolderOptions& folder, const InsertionRequest& request,
                         std::size_t workers) {
  ThreadPoolExecutor executor(workers);
  const PlanResult plan = read_plan(out, folder, executor);
  if (!plan.context) throw InputError(plan.error);
  CancelToken cancel;
  tandem::client::TerminalProgress progress;
  const nlohmann::json doc = evaluate_plan_insertions(plan, request, executor, cancel, progress);
  const std::string file = out + "/insertion.json", tmp = file + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << doc.dump(2) << "\n";
    if (!f.flush()) throw InputError(file + ": cannot write the file");
  }
  std::filesystem::rename(tmp, file);
  std::printf("%s\n", tandem::sim::insertion_summary(doc).at("text").get<std::string>().c_str());
  std::printf("wrote %s\n", file.c_str());
  return 0;
}

// `tandem train`: PPO on the insertion steps of one plan folder (an assembly specialist) or several (a generalist).
int run_train_command(TrainRequest request, std::size_t workers) {
  ThreadPoolExecutor executor(workers);
  CancelToken cancel;
  tandem::client::TerminalProgress progress;
  const std::uint64_t per_epoch = request.ppo.envs * static_cast<std::uint64_t>(request.ppo.horizon);
  const std::uint64_t total = (request.train.steps + per_epoch - 1) / per_epoch * per_epoch;
  // The running success rate: the episodes of the last epochs that hold at least 1024 of them.
  std::vector<std::pair<std::uint64_t, double>> recent;
  const auto log = train_insertion_policy(request, executor, cancel, [&](const tandem::learn::TrainRecord& r) {
    recent.emplace_back(r.episodes, r.success_rate * static_cast<double>(r.episodes));
    std::uint64_t episodes = 0;
    double successes = 0;
    for (auto it = recent.rbegin(); it != recent.rend() && episodes < 1024; ++it) episodes += it->first, successes += it->second;
    const std::string rate = episodes ? format("%.1f %%", 100 * successes / static_cast<double>(episodes)) : "-";
    progress.progress("train", static_cast<double>(r.steps) / static_cast<double>(total),
                      format("%.2fM of %.2fM env-steps, success %s, sigma %.2f, %.0f s", r.steps / 1e6, total / 1e6,
                             rate.c_str(), r.sigma, r.seconds));
  });
  if (!log.empty() && log.back().steps < total) {
    std::printf("paused %s at %llu of %llu env-steps after %.0f s at an episode start; wrote %s/checkpoint.pt "
                "(the same command resumes) and the policy so far in snapshot/\n",
                request.out.filename().c_str(), static_cast<unsigned long long>(log.back().steps),
                static_cast<unsigned long long>(total), log.back().seconds, request.out.c_str());
    return 0;
  }
  std::printf("trained %s: %llu env-steps in %.0f s; wrote %s/policy.pt and policy.json\n",
              request.out.filename().c_str(),
              static_cast<unsigned long long>(log.empty() ? 0 : log.back().steps),
              log.empty() ? 0.0 : log.back().seconds, request.out.c_str());
  return 0;
}

// Writes the page to `file` (through a temporary name, so a reader never sees half of it) or to stdout.
int run_view_command(const std::string& out, const std::string& file, const tandem::client::ViewOptions& options) {
  if (file.empty()) {
    tandem::client::write_view(out, options, std::cout);
    std::cout.flush();
    return std::cout ? 0 : 1;
  }
  const std::string tmp = file + ".tmp";
  {
    std::ofstream html(tmp, std::ios::binary);
    if (!html) throw InputError("--output " + file + ": cannot write " + tmp);
    tandem::client::write_view(out, options, html);
    if (!html.flush()) throw InputError("--output " + file + ": writing " + tmp + " failed");
  }
  std::filesystem::rename(tmp, file);
  std::fprintf(stderr, "wrote %s\n", file.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"tandem: dual-arm assembly planning (Fabrica method)"};
  app.require_subcommand(1);

  auto* plan = app.add_subcommand("plan", "Run the planning pipeline in-process, without a daemon");
  std::string dir, out;
  PlanRequest request;
  request.unit_field = "--unit";
  std::size_t workers = 0;
  plan->add_option("ASSEMBLY", dir, "Folder with one mesh or STEP file per part, or one STEP assembly file")
      ->required();
  plan->add_option("--out", out, "Output folder for report.json and the stage artifacts")->required();
  plan->add_option("--unit", request.unit, "Unit of the mesh files: mm, cm or m (default: assembly.json, else cm)");
  plan->add_option("--workcell", request.workcell, "Workcell name (panda, panda_urdf, ur5e, xarm7) or a workcell JSON / URDF file")
      ->capture_default_str();
  plan->add_option("--seed", request.seed, "Seed of every random choice")->capture_default_str();
  std::string stage_list;
  for (const auto& s : stage_names()) stage_list += (stage_list.empty() ? "" : ", ") + s;
  plan->add_option("--stages", request.stages, "Stop after this stage (running the stages it needs): " + stage_list);
  plan->add_option("--workers", workers, "Worker threads (0 = number of cores)")->capture_default_str();
  plan->add_option("--max-parts", request.max_parts, "Refuse assemblies with more parts")->capture_default_str();
  plan->add_option("--max-triangles", request.max_triangles, "Refuse assemblies with more triangles in all")->capture_default_str();
  plan->add_flag("--repair", request.repair, "Repair the meshes before validation (stitch, fill small holes, unite overlaps)");
  plan->add_option("--option", request.options,
                   "STAGE.KEY=VALUE: an option for a stage, as assembly.json's stage_options (repeatable; for "
                   "example insertion.train_insertion=200000)");

  auto* example = app.add_subcommand("example", "Write an example assembly generated by tandem itself");
  std::string example_name, example_out;
  std::string names;
  for (const auto& n : example_names()) names += (names.empty() ? "" : ", ") + n;
  example->add_option("NAME", example_name, "One of: " + names)->required();
  example->add_option("--out", example_out, "Folder to write the part meshes and assembly.json into")->required();
  std::string example_format = "obj";
  example->add_option("--format", example_format, "Mesh format: obj, stl, stl-ascii, ply, ply-ascii, gltf, glb, 3mf")
      ->capture_default_str();

  auto* view =
      app.add_subcommand("view", "Write one self-contained HTML page that animates the plan in an output folder");
  std::string view_out, view_file, view_assembly;
  tandem::client::ViewOptions view_options;
  view->add_option("OUT_DIR", view_out, "Output folder of `tandem plan --out` or `tandem fetch --out`")->required();
  view->add_option("--output,-o", view_file, "Write the page to this file (default: standard output)");
  view->add_option("--assembly", view_assembly,
                   "The plan's assembly folder (default: report.json's input.assembly_dir)");
  view->add_option("--workcell", view_options.workcell, "The plan's workcell (default: report.json's input.workcell)");
  view->add_option("--max-frames", view_options.max_frames, "Most animation frames; longer motions are subsampled")
      ->capture_default_str();

  auto* evaluate = app.add_subcommand(
      "evaluate", "Simulate the insertion steps of a plan folder with socket noise (open loop or a learned policy)");
  std::string evaluate_out, evaluate_socket = "subassembly";
  PlanFolderOptions evaluate_folder;
  InsertionRequest evaluate_request;
  std::size_t evaluate_workers = 0;
  evaluate->add_option("OUT_DIR", evaluate_out, "Output folder of `tandem plan --out` (through motion)")->required();
  evaluate->add_option("--policy", evaluate_request.policy,
                       "openloop, gaussian (residuals from N(0, 1), as an untrained policy explores), or a policy folder of "
                       "`tandem train` (policy.pt, policy.json)")
      ->capture_default_str();
  evaluate->add_option("--trials", evaluate_request.trials, "Episodes in all, spread round-robin over the steps")
      ->capture_default_str();
  evaluate->add_option("--seed", evaluate_request.seed, "Seed of the socket noise and the policy's action noise")
      ->capture_default_str();
  evaluate->add_option("--socket", evaluate_socket,
                       "subassembly (every part placed at that step) or predecessor (the plug's precedence "
                       "predecessor only, as the paper's Table 3)")
      ->capture_default_str();
  evaluate->add_option("--assembly", evaluate_folder.assembly,
                       "The plan's assembly folder (default: report.json's input.assembly_dir)");
  evaluate->add_option("--workcell", evaluate_folder.workcell, "The plan's workcell (default: report.json's)");
  evaluate->add_option("--workers", evaluate_workers, "Worker threads (0 = number of cores)")->capture_default_str();

  auto* train = app.add_subcommand(
      "train", "Train an insertion policy (PPO) on plan folders: one is an assembly specialist, several a generalist");
  std::vector<std::string> train_plans;
  std::string train_out, train_socket = "subassembly";
  TrainRequest train_request;
  std::size_t train_workers = 0;
  train->add_option("OUT_DIR", train_plans, "Output folders of `tandem plan --out` (through motion)")->required();
  train->add_option("--out", train_out, "The policy folder (policy.pt, policy.json, train.log, checkpoint.pt)")
      ->required();
  train->add_option("--steps", train_request.train.steps, "Env-steps in all (the reference's 1500 epochs)")
      ->capture_default_str();
  train->add_option("--envs", train_request.ppo.envs, "Environments stepped together")->capture_default_str();
  train->add_option("--seed", train_request.train.seed, "Seed of the run")->capture_default_str();
  train->add_option("--socket", train_socket, "subassembly or predecessor (as `tandem evaluate --socket`)")
      ->capture_default_str();
  train->add_option("--name", train_request.name, "The policy's name in reports (default: the folder's name)");
  train->add_option("--checkpoint-seconds", train_request.train.checkpoint_seconds,
                    "Least time between checkpoints (taken after an epoch)")
      ->capture_default_str();
  train->add_option("--pause-after", train_request.train.pause_after_seconds,
                    "Seconds of training after which the run stops at the next episode start with a small checkpoint "
                    "(0: train to --steps)")
      ->capture_default_str();
  train->add_option("--workers", train_workers, "Worker threads (0 = number of cores)")->capture_default_str();

  tandem::client::DaemonCommands daemon_commands(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; every usage error exits 2, the code the command-line contract promises (not CLI11's own).
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (daemon_commands.parsed()) return daemon_commands.run();
  try {
    if (plan->parsed()) return run_plan_command(dir, out, request, workers);
    if (train->parsed()) {
      for (const auto& p : train_plans) train_request.plans.push_back(p);
      train_request.out = train_out;
      train_request.socket = tandem::sim::parse_socket_mode(train_socket, "--socket");
      for (int i = 0; i < argc; ++i) train_request.command += (i ? " " : "") + std::string(argv[i]);
      return run_train_command(std::move(train_request), train_workers);
    }
    if (evaluate->parsed()) {
      evaluate_request.socket = tandem::sim::parse_socket_mode(evaluate_socket, "--socket");
      return run_evaluate_command(evaluate_out, evaluate_folder, evaluate_request, evaluate_workers);
    }
    if (view->parsed()) {
      view_options.assembly = view_assembly;
      return run_view_command(view_out, view_file, view_options);
    }
    if (example->parsed()) {
      const Example ex = make_example(example_name);
      tandem::fixture::write_example(ex, example_out, tandem::fixture::parse_mesh_format(example_format));
      std::printf("wrote example '%s' (%s): %zu parts to %s\n", ex.name.c_str(), ex.description.c_str(),
                  ex.parts.size(), example_out.c_str());
      return 0;
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "tandem: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandem: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
