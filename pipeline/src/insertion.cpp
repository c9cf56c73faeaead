#include "tandem/pipeline/insertion.h"

#include <fstream>

#include "tandem/learn/policy.h"
#include "tandem/planner/error.h"
#include "tandem/planner/format.h"

namespace tandem::pipeline {

namespace fs = std::filesystem;
using planner::InputError;

sim::InsertionSource insertion_source(const PlanResult& plan, sim::SocketMode socket,
                                      const sim::InsertionSettings& settings) {
  const auto* precedence = plan.get<planner::PrecedenceResult>("precedence");
  const auto* motion = plan.get<planner::MotionResult>("motion");
  if (!precedence || !motion || motion->status != planner::Status::Succeeded)
    throw InputError("insertion: the plan of " + plan.assembly_dir.string() +
                     " has no succeeded motion stage (motion.json) to take its insertions from");
  const planner::Assembly& assembly = *plan.assembly();
  const planner::Workcell& workcell = plan.context->workcell();
  std::string name = fs::path(plan.assembly_dir).filename().string();
  if (name.empty()) name = fs::path(plan.assembly_dir).parent_path().filename().string();
  return {name, &assembly, &workcell, sim::insertion_tasks(assembly, *precedence, *motion, workcell, socket, settings)};
}

nlohmann::json evaluate_plan_insertions(const PlanResult& plan, const InsertionRequest& request,
                                        planner::Executor& executor, const planner::CancelToken& cancel,
                                        planner::ProgressSink& progress) {
  progress.progress("insertion", 0.0, "building the distance fields");
  auto scene = std::make_shared<const sim::InsertionScene>(
      std::vector<sim::InsertionSource>{insertion_source(plan, request.socket, request.settings)}, request.settings,
      executor);
  std::unique_ptr<sim::InsertionPolicy> policy;
  if (request.policy == "openloop")
    policy = std::make_unique<sim::OpenLoopPolicy>();
  else
    policy = std::make_unique<learn::StochasticPolicy>(learn::PolicyModel::load(request.policy), request.seed);
  std::vector<sim::InsertionEvaluation> evaluations{
      sim::evaluate_insertion(scene, *policy, request.trials, request.seed, executor, cancel, progress)};
  return sim::insertion_json(*scene, evaluations);
}

std::vector<learn::TrainRecord> train_insertion_policy(const TrainRequest& request, planner::Executor& executor,
                                                       const planner::CancelToken& cancel,
                                                       const std::function<void(const learn::TrainRecord&)>& on_epoch) {
  if (request.plans.empty()) throw InputError("train: name at least one plan folder");
  if (request.out.empty()) throw InputError("train: --out names the policy folder");
  std::vector<PlanResult> plans;
  std::vector<sim::InsertionSource> sources;
  const sim::InsertionSettings settings;
  for (const fs::path& dir : request.plans) {
    plans.push_back(read_plan(dir, {}, executor));
    if (!plans.back().context) throw InputError(dir.string() + ": " + plans.back().error);
  }
  for (const PlanResult& p : plans) sources.push_back(insertion_source(p, request.socket, settings));
  auto scene = std::make_shared<const sim::InsertionScene>(sources, settings, executor);
  learn::TrainOptions options = request.train;
  if (options.checkpoint.empty()) options.checkpoint = request.out / "checkpoint.pt";
  learn::Trainer trainer(scene, request.ppo, options, executor);
  fs::create_directories(request.out);
  std::ofstream log(request.out / "train.log", std::ios::app);
  trainer.run(cancel, [&](const learn::TrainRecord& r) {
    log << planner::format("steps %llu episodes %llu success %.4f reward %.3f actor %.5f critic %.5f entropy %.4f "
                           "sigma %.4f seconds %.1f\n",
                           static_cast<unsigned long long>(r.steps), static_cast<unsigned long long>(r.episodes),
                           r.success_rate, r.mean_reward, r.actor_loss, r.critic_loss, r.entropy, r.sigma, r.seconds);
    log.flush();
    if (on_epoch) on_epoch(r);
  });
  nlohmann::json plan_names = nlohmann::json::array();
  for (const auto& s : sources) plan_names.push_back(s.name);
  trainer.save_policy(request.out, {{"name", request.name.empty() ? request.out.filename().string() : request.name},
                                    {"command", request.command},
                                    {"seed", options.seed},
                                    {"socket", sim::to_string(request.socket)},
                                    {"plans", plan_names}});
  return trainer.log();
}

}  // namespace tandem::pipeline
