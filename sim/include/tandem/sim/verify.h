#pragma once
// The verify stage: every arm motion of motion.json simulated in Simbody under computed-torque control, and each
// sub-assembly of the sequence simulated for stability. A failing verdict fails the job, naming the task or step.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/sequence.h"
#include "tandem/planner/status.h"
#include "tandem/sim/verification.h"

namespace tandem::sim {

/// Settings of the verify stage.
struct VerifyOptions {
  TrackingOptions tracking;
  StabilityOptions stability;
  bool check_stability = true;  ///< false: trajectories only (the steps list stays empty)
  bool check_scene = true;      ///< false: the simulated configurations are not checked against the motion scene
  planner::MotionOptions motion;  ///< the options the motion was planned with (its scene's closed_slack_ratio)
};

/// Outcome of the verify stage: Succeeded when every task passes and every step is stable, else Failed with the
/// failures in `message` (one clause per failing task or step); `verification` holds every measured margin.
struct VerifyResult {
  planner::Status status = planner::Status::Succeeded;
  std::string message;
  Verification verification;
};

/// The arm motions of a motion result (gripper commands have no joint samples and are left out), each with the
/// index of its task in motion.json in `indices`.
std::vector<ArmTask> arm_tasks(const planner::MotionResult& motion, std::vector<std::size_t>& indices);

/// Verifies the planned motions (tracked in Simbody, each simulated configuration checked against the motion scene
/// of `pickup`'s fixture and poses) and the sub-assemblies of `sequence`. TaskReport::index is the task's index in
/// motion.json. Throws planner::InputError when motion did not succeed or its tasks are malformed; throws Cancelled.
VerifyResult verify_plan(const planner::Assembly& assembly, const planner::SequenceResult& sequence,
                         const planner::MotionResult& motion, const planner::Workcell& workcell,
                         const planner::PickupScene& pickup, const VerifyOptions& options, planner::Executor& executor, const planner::CancelToken& cancel,
                         planner::ProgressSink& progress);

/// The stage checkpoint: verification.json (tandem.verification/3), from which the result reads back exactly.
nlohmann::json verify_json(const VerifyResult& result);
VerifyResult verify_from_json(const nlohmann::json& document);

/// The summary of a verification.json: "text" (the verdict and the failures, or the worst margins when it passes)
/// and `verdict`, `tasks`, `failing` (the failure clauses), `steps`, `unstable_steps`.
nlohmann::json verify_summary(const nlohmann::json& document);

}  // namespace tandem::sim
