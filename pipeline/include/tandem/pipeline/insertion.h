#pragma once
// Insertion policies of a plan (paper §4, docs/insertion.md, docs/learning.md): `tandem evaluate` simulates a plan
// folder's insertion steps with socket noise, open loop or with a learned policy, into insertion.json
// (tandem.insertion/1); `tandem train` trains a policy on one plan folder (an assembly specialist) or several (a
// generalist).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/learn/ppo.h"
#include "tandem/pipeline/pipeline.h"
#include "tandem/sim/insertion.h"

namespace tandem::pipeline {

/// What an insertion evaluation is asked to do.
struct InsertionRequest {
  /// "openloop"; "gaussian" (residuals from N(0, 1): what an untrained policy explores); or a policy folder
  /// (policy.pt, policy.json)
  std::string policy = "openloop";
  std::size_t trials = 1024;        ///< episodes in all, spread round-robin over the steps
  std::uint64_t seed = 0;           ///< the socket noise and the policy's action noise derive from it
  sim::SocketMode socket = sim::SocketMode::Subassembly;
  sim::InsertionSettings settings;
};

/// The insertion tasks of a plan run that reached the motion stage, named after its assembly folder. Throws
/// InputError when the run has no succeeded motion result.
sim::InsertionSource insertion_source(const PlanResult& plan, sim::SocketMode socket,
                                      const sim::InsertionSettings& settings);

/// Evaluates the insertion steps of a plan run that reached the motion stage: the `tandem.insertion/1` document.
/// Throws InputError when the run has no succeeded motion result or the policy cannot be read; throws Cancelled.
nlohmann::json evaluate_plan_insertions(const PlanResult& plan, const InsertionRequest& request,
                                        planner::Executor& executor, const planner::CancelToken& cancel,
                                        planner::ProgressSink& progress);

/// The `insertion` stage's settings (DESIGN.md pipeline step 7): the policy it runs beside open loop and the
/// trials of each evaluation.
struct InsertionStageOptions {
  std::string policy;         ///< a policy folder; "" = the shipped generalist (learn::shipped_generalist())
  std::size_t trials = 128;   ///< episodes per evaluation, spread round-robin over the insertion steps
  sim::SocketMode socket = sim::SocketMode::Subassembly;
};

/// What the `insertion` stage leaves: insertion.json (tandem.insertion/1 with a `policy` field: the policy it ran,
/// or null with the reason) and that policy's files, written as policy/policy.pt and policy/policy.json.
struct InsertionStageResult {
  nlohmann::json document;
  std::vector<File> files;
};

/// Runs the `insertion` stage on a context that holds the precedence and motion results: every insertion step of
/// the motion plan with socket noise, open loop and with the policy. Throws InputError when the policy folder
/// is unreadable, Cancelled.
InsertionStageResult run_insertion_stage(const Context& context, const planner::CancelToken& cancel,
                                         planner::ProgressSink& progress);
/// The stage's result from its document (the policy files read again from the folder it names). Throws InputError.
InsertionStageResult insertion_stage_from_json(const nlohmann::json& document);
/// The stage_options keys the stage reads: train_insertion, envs, trials, checkpoint_seconds.
std::vector<std::string> insertion_stage_option_keys();
/// The stage's lines for the CLI: each evaluation's overall rate, and which policy ran.
Summary insertion_stage_summary(const nlohmann::json& document);

/// What `tandem train` is asked to do.
struct TrainRequest {
  std::vector<std::filesystem::path> plans;  ///< plan output folders (through motion)
  std::filesystem::path out;                 ///< the policy folder: policy.pt, policy.json, train.log, checkpoint.pt
  std::string name;                          ///< the policy's name in reports; empty: the folder's name
  std::string command;                       ///< the command line, for the provenance
  sim::SocketMode socket = sim::SocketMode::Subassembly;
  learn::PpoSettings ppo;
  learn::TrainOptions train;  ///< its checkpoint is out/checkpoint.pt unless set
};

/// Trains a policy on the insertion steps of the plans (resuming from the checkpoint in `out` when there is one),
/// writes the policy folder, and returns the trainer's log. A run paused by train.pause_after_seconds writes
/// checkpoint.pt, train.log and the policy so far as `snapshot/` (policy.pt and policy.json with `paused_at_steps`;
/// its last record's steps are short of the budget). Throws InputError for a plan
/// folder without motion; throws Cancelled (the checkpoint stays).
std::vector<learn::TrainRecord> train_insertion_policy(const TrainRequest& request, planner::Executor& executor,
                                                       const planner::CancelToken& cancel,
                                                       const std::function<void(const learn::TrainRecord&)>& on_epoch);

}  // namespace tandem::pipeline
