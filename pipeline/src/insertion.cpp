#include "tandem/pipeline/insertion.h"

#include "tandem/planner/error.h"

namespace tandem::pipeline {

using planner::InputError;

nlohmann::json evaluate_plan_insertions(const PlanResult& plan, const InsertionRequest& request,
                                        planner::Executor& executor, const planner::CancelToken& cancel,
                                        planner::ProgressSink& progress) {
  const auto* precedence = plan.get<planner::PrecedenceResult>("precedence");
  const auto* motion = plan.get<planner::MotionResult>("motion");
  if (!precedence || !motion || motion->status != planner::Status::Succeeded)
    throw InputError("insertion: the plan has no succeeded motion stage (motion.json) to take its insertions from");
  const planner::Assembly& assembly = *plan.assembly();
  const planner::Workcell& workcell = plan.context->workcell();
  progress.progress("insertion", 0.0, "building the distance fields");
  auto scene = std::make_shared<const sim::InsertionScene>(
      assembly, workcell,
      sim::insertion_tasks(assembly, *precedence, *motion, workcell, request.socket, request.settings),
      request.settings, executor);
  if (request.policy != "openloop")
    throw InputError("--policy " + request.policy + ": learned policies are not available in this build");
  sim::OpenLoopPolicy open_loop;
  std::vector<sim::InsertionEvaluation> evaluations{
      sim::evaluate_insertion(scene, open_loop, request.trials, request.seed, executor, cancel, progress)};
  return sim::insertion_json(*scene, evaluations);
}

}  // namespace tandem::pipeline
