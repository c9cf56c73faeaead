#pragma once
// policy.pt and policy.json (libtorch; only learn/src sees this header): the actor written as TorchScript from C++
// (no Python), and the document that says how to run it.
#include <torch/torch.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "tandem/learn/ppo.h"
#include "tandem/sim/insertion.h"

namespace tandem::learn::detail {

/// What policy.pt holds: the actor's layers (weight [out, in], bias [out]), log σ and the observation normaliser.
struct PolicyWeights {
  std::vector<torch::Tensor> weights, biases;
  torch::Tensor log_std, obs_mean, obs_var;
  double obs_clip = 5.0;
};

/// policy.json without provenance: format, observation, action pipeline, controller, network, normaliser.
nlohmann::json policy_json(const sim::InsertionScene& scene, const std::vector<int>& hidden, const PolicyWeights& w,
                           double obs_clip);

/// The success rate against env-steps, at most 200 points (each the episodes of its span of epochs).
nlohmann::json success_curve(const std::vector<TrainRecord>& log);

/// Writes dir/policy.pt and dir/policy.json (each through a temporary name).
void write_policy(const std::filesystem::path& dir, const PolicyWeights& w, const nlohmann::json& info);

}  // namespace tandem::learn::detail
