#pragma once
// Insertion evaluation of a plan (`tandem evaluate`, docs/insertion.md): the plan's insertion steps simulated with
// socket noise, open loop or a learned policy, as insertion.json (tandem.insertion/1).
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tandem/pipeline/pipeline.h"
#include "tandem/sim/insertion.h"

namespace tandem::pipeline {

/// What an insertion evaluation is asked to do.
struct InsertionRequest {
  std::string policy = "openloop";  ///< "openloop", or a policy folder (policy.pt, policy.json)
  std::size_t trials = 1024;        ///< episodes in all, spread round-robin over the steps
  std::uint64_t seed = 0;           ///< the socket noise and the policy's action noise derive from it
  sim::SocketMode socket = sim::SocketMode::Subassembly;
  sim::InsertionSettings settings;
};

/// Evaluates the insertion steps of a plan run that reached the motion stage: the `tandem.insertion/1` document.
/// Throws InputError when the run has no succeeded motion result or the policy cannot be read; throws Cancelled.
nlohmann::json evaluate_plan_insertions(const PlanResult& plan, const InsertionRequest& request,
                                        planner::Executor& executor, const planner::CancelToken& cancel,
                                        planner::ProgressSink& progress);

}  // namespace tandem::pipeline
