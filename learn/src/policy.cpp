#include "tandem/learn/policy.h"

#include <torch/script.h>

#include <cmath>
#include <fstream>

#include "tandem/planner/error.h"
#include "tandem/planner/json.h"

namespace tandem::learn {

namespace fs = std::filesystem;
using planner::InputError;

struct PolicyModel::Impl {
  mutable torch::jit::Module module;
  Eigen::Vector3d sigma;
};

PolicyModel::~PolicyModel() = default;

fs::path shipped_generalist() { return fs::path(TANDEM_POLICY_DIR) / "generalist"; }

std::shared_ptr<const PolicyModel> PolicyModel::load(const fs::path& dir) {
  const fs::path pt = dir / "policy.pt", js = dir / "policy.json";
  if (!fs::exists(pt)) throw InputError(pt.string() + ": not found (a policy folder holds policy.pt and policy.json)");
  if (!fs::is_regular_file(js))
    throw InputError(js.string() + ": not found (a policy folder holds policy.pt and policy.json)");
  std::shared_ptr<PolicyModel> p(new PolicyModel);
  p->info_ = planner::codec::read_json_file(js);
  if (p->info_.value("format", std::string()) != "tandem.policy/1")
    throw InputError(js.string() + ": expected format tandem.policy/1, got " + p->info_.value("format", std::string("none")));
  p->impl_ = std::make_unique<Impl>();
  p->dir_ = dir;
  try {
    p->impl_->module = torch::jit::load(pt.string());
    p->impl_->module.eval();
    torch::NoGradGuard guard;
    const torch::Tensor out = p->impl_->module.forward({torch::zeros({1, 3})}).toTensor();
    const torch::Tensor sigma = p->impl_->module.run_method("std").toTensor().to(torch::kFloat64).contiguous();
    if (out.dim() != 2 || out.size(0) != 1 || out.size(1) != 3 || sigma.numel() != 3)
      throw InputError(pt.string() + ": expected a policy of 3 observations and 3 actions");
    for (int k = 0; k < 3; ++k) p->impl_->sigma[k] = sigma.data_ptr<double>()[k];
  } catch (const c10::Error& e) {
    throw InputError(pt.string() + ": not a tandem policy (" + e.what_without_backtrace() + ")");
  }
  return p;
}

void PolicyModel::mean(const float* observations, std::size_t n, float* actions) const {
  torch::NoGradGuard guard;
  const torch::Tensor obs =
      torch::from_blob(const_cast<float*>(observations), {static_cast<std::int64_t>(n), 3}, torch::kFloat32);
  const torch::Tensor out = impl_->module.forward({obs}).toTensor().contiguous();
  std::memcpy(actions, out.data_ptr<float>(), n * 3 * sizeof(float));
}

Eigen::Vector3d PolicyModel::sigma() const { return impl_->sigma; }

StochasticPolicy::StochasticPolicy(std::shared_ptr<const PolicyModel> model, std::uint64_t seed, bool deterministic)
    : model_(std::move(model)), state_(seed), deterministic_(deterministic) {
  name_ = model_->info().value("name", model_->dir().filename().string());
  if (name_.empty()) name_ = "policy";
}

void StochasticPolicy::act(const float* observations, std::size_t n, float* actions) {
  model_->mean(observations, n, actions);
  if (!deterministic_) sim::add_action_noise(actions, n, model_->sigma(), state_);
}

InsertionController::InsertionController(std::shared_ptr<const PolicyModel> model, const sim::PathFrame& frame,
                                         const Eigen::Vector3d& plug_from_fingertip, const ControllerOptions& options)
    : model_(model), frame_(frame), offset_(plug_from_fingertip), options_(options),
      policy_(std::move(model), options.seed, options.deterministic) {}

void InsertionController::reset(const Eigen::Vector3d& fingertip) {
  target_ = fingertip;
  action_.setZero();
}

Eigen::Vector3d InsertionController::observation(const Eigen::Vector3d& fingertip) const {
  return frame_.to_frame(frame_.goal - (fingertip + offset_));
}

Eigen::Vector3d InsertionController::next_target(const Eigen::Vector3d& fingertip) {
  const Eigen::Vector3d o = observation(fingertip);
  const float obs[3] = {static_cast<float>(o.x()), static_cast<float>(o.y()), static_cast<float>(o.z())};
  float a[3];
  policy_.act(obs, 1, a);
  action_ = Eigen::Vector3d(a[0], a[1], a[2]);
  const Eigen::Vector3d delta = frame_.target_delta(action_, fingertip + offset_, options_.action_scale, false);
  target_ = sim::next_target(options_.rule, frame_, target_, fingertip, delta);
  return target_;
}

}  // namespace tandem::learn
