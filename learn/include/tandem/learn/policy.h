#pragma once
// A trained insertion policy as a cell runs it: policy.pt (TorchScript) and policy.json from `tandem train`, the
// stochastic evaluation policy of the insertion environment, and the deployment controller (paper §4.3 PLAI).
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "tandem/sim/insertion.h"

namespace tandem::learn {

/// The folder of the generalist shipped with tandem, `learn/policies/generalist/` (policy.pt, policy.json,
/// train.log, the command that trained it); it holds no policy.pt until one is committed.
std::filesystem::path shipped_generalist();

/// policy.pt loaded with libtorch: the action mean of an observation, σ, and the policy.json beside it.
class PolicyModel {
 public:
  /// `dir`: a folder with policy.pt and policy.json. Throws InputError naming the file when either is missing or
  /// malformed (wrong observation or action size).
  static std::shared_ptr<const PolicyModel> load(const std::filesystem::path& dir);
  ~PolicyModel();
  /// Action means (n×3) of observations (n×3), row-major. Thread-safe.
  void mean(const float* observations, std::size_t n, float* actions) const;
  /// σ per action dimension.
  Eigen::Vector3d sigma() const;
  const nlohmann::json& info() const { return info_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  PolicyModel() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  nlohmann::json info_;
  std::filesystem::path dir_;
};

/// The insertion environment's view of a trained policy: actions drawn from N(mean, σ) with a generator seeded once
/// (the reference evaluates stochastically), or the mean when `deterministic`.
class StochasticPolicy final : public sim::InsertionPolicy {
 public:
  StochasticPolicy(std::shared_ptr<const PolicyModel> model, std::uint64_t seed, bool deterministic = false);
  std::string name() const override { return name_; }
  void act(const float* observations, std::size_t n, float* actions) override;

 private:
  std::shared_ptr<const PolicyModel> model_;
  std::uint64_t state_;
  bool deterministic_;
  std::string name_;
};

/// How the controller runs a policy: the target rule (sim::TargetRule: as in simulation, or PLAI), the action scale,
/// and whether it samples.
struct ControllerOptions {
  sim::TargetRule rule;
  double action_scale = 0.005;  ///< m per unit action (the reference's real robot uses 0.001)
  bool deterministic = false;   ///< the action mean instead of a sample
  std::uint64_t seed = 0;
};

/// Runs a trained policy on one insertion of a plan, for a cell: each call turns the measured fingertip position
/// (the grasp centre, world, m) into the next impedance target (world, m); the orientation target stays the one at
/// the start. The plug's tracked point follows from the grasp: its offset from the fingertip, world axes.
class InsertionController {
 public:
  InsertionController(std::shared_ptr<const PolicyModel> model, const sim::PathFrame& frame,
                      const Eigen::Vector3d& plug_from_fingertip, const ControllerOptions& options = {});
  /// Starts an insertion with the fingertip at `fingertip` (the first target is that point).
  void reset(const Eigen::Vector3d& fingertip);
  /// The observation the policy gets for a measured fingertip: T(goal − plug point), path frame.
  Eigen::Vector3d observation(const Eigen::Vector3d& fingertip) const;
  /// The next target for a measured fingertip.
  Eigen::Vector3d next_target(const Eigen::Vector3d& fingertip);
  /// The last action the policy gave (before clamping).
  const Eigen::Vector3d& last_action() const { return action_; }

 private:
  std::shared_ptr<const PolicyModel> model_;
  sim::PathFrame frame_;
  Eigen::Vector3d offset_;
  ControllerOptions options_;
  StochasticPolicy policy_;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d action_ = Eigen::Vector3d::Zero();
};

}  // namespace tandem::learn
