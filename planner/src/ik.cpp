#include "tandem/planner/ik.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <tuple>

#include "tandem/planner/error.h"

namespace tandem::planner {

const char* to_string(IkStatus status) {
  switch (status) {
    case IkStatus::Solved:
      return "solved";
    case IkStatus::Unreachable:
      return "unreachable";
    case IkStatus::JointLimits:
      return "joint_limits";
  }
  return "?";
}

JointBounds joint_bounds(const RobotModel& model, const LimitRules& rules) {
  if (!(rules.reduced_limit >= 0.0 && rules.reduced_limit < 0.5))
    throw InputError("robot '" + model.name() + "': reduced_limit must be in [0, 0.5), got " +
                     std::to_string(rules.reduced_limit));
  JointBounds b{model.lower_limits(), model.upper_limits()};
  const Eigen::VectorXd shrink = rules.reduced_limit * (b.upper - b.lower);
  b.lower += shrink;
  b.upper -= shrink;
  if (rules.joint1_max) b.upper[0] = std::min(b.upper[0], *rules.joint1_max);
  if (rules.joint1_min) b.lower[0] = std::max(b.lower[0], *rules.joint1_min);
  for (int k = 0; k < model.dof(); ++k)
    if (!(b.lower[k] <= b.upper[k]))
      throw InputError("robot '" + model.name() + "', joint '" + model.joints()[k].name + "': limit rules leave an " +
                       "empty range [" + std::to_string(b.lower[k]) + ", " + std::to_string(b.upper[k]) + "]");
  return b;
}

std::pair<double, double> pose_error(const RobotModel& model, const Eigen::Isometry3d& base, const JointRef& q,
                                     const Eigen::Isometry3d& target) {
  const Eigen::Isometry3d t = model.tip_pose(q, base);
  return {(t.translation() - target.translation()).norm(), rotation_angle_between(t.linear(), target.linear())};
}

namespace {

// Ceres logs through glog; initialise it once, to stderr only and errors only (no log files, no INFO spam).
void init_logging_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    FLAGS_logtostderr = true;
    FLAGS_minloglevel = google::GLOG_ERROR;
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("tandem");
  });
}

// 12 residuals: tip position − target (3), then w·(R − R_target) column-major (9); one parameter block q.
// Analytic Jacobian of a revolute chain: with w_i the world joint axis and o_i its origin,
// ∂p/∂q_i = w_i × (p − o_i) and ∂R/∂q_i = [w_i]× R.
class PoseCost final : public ceres::CostFunction {
 public:
  PoseCost(const RobotModel& model, const Eigen::Isometry3d& base, double weight)
      : model_(model), base_(base), weight_(weight), n_(model.dof()) {
    set_num_residuals(12);
    mutable_parameter_block_sizes()->push_back(n_);
  }
  void set_target(const Eigen::Isometry3d& t) { target_ = t; }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> q(params[0], n_);
    model_.forward(q, base_, poses_);
    const Eigen::Vector3d p = poses_.tip.translation();
    const Eigen::Matrix3d r = poses_.tip.linear();
    Eigen::Map<Eigen::Matrix<double, 12, 1>> res(residuals);
    res.head<3>() = p - target_.translation();
    Eigen::Map<Eigen::Matrix3d>(residuals + 3) = weight_ * (r - target_.linear());
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 12, Eigen::Dynamic, Eigen::RowMajor>> jac(jacobians[0], 12, n_);
      for (int i = 0; i < n_; ++i) {
        const Eigen::Isometry3d& f = poses_.joints[i];
        const Eigen::Vector3d w = f.linear() * model_.joints()[i].axis;
        jac.block<3, 1>(0, i) = w.cross(p - f.translation());
        for (int c = 0; c < 3; ++c) jac.block<3, 1>(3 + 3 * c, i) = weight_ * w.cross(r.col(c));
      }
    }
    return true;
  }

 private:
  const RobotModel& model_;
  const Eigen::Isometry3d base_;
  const double weight_;
  const int n_;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  mutable ChainPoses poses_;  // scratch: one solver object per thread
};

// Stops as soon as the residual is far below both tolerances: LM converges quadratically there, so waiting for
// Ceres' relative tolerances only burns iterations.
class StopWhenSmall final : public ceres::IterationCallback {
 public:
  explicit StopWhenSmall(double cost) : cost_(cost) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    return s.cost < cost_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  double cost_;
};

}  // namespace

struct IkSolver::Impl {
  std::shared_ptr<const RobotModel> model;
  Eigen::Isometry3d base;
  JointBounds bounds;
  IkOptions options;
  Eigen::VectorXd q;         // Ceres parameter block
  PoseCost* cost = nullptr;  // owned by `problem`
  std::unique_ptr<ceres::Problem> problem;
  std::unique_ptr<StopWhenSmall> stop;
  ceres::Solver::Options solver_options;

  void set_bounded(bool bounded) {
    const double big = std::numeric_limits<double>::max();
    for (int k = 0; k < model->dof(); ++k) {
      problem->SetParameterLowerBound(q.data(), k, bounded ? bounds.lower[k] : -big);
      problem->SetParameterUpperBound(q.data(), k, bounded ? bounds.upper[k] : big);
    }
  }

  // One Ceres solve from `start`; q holds the result, the return value its FK-verified errors.
  std::pair<double, double> attempt(const Eigen::VectorXd& start, const Eigen::Isometry3d& target) {
    q = start;
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, problem.get(), &summary);
    return pose_error(*model, base, q, target);
  }

  bool within_tolerance(const std::pair<double, double>& e) const {
    return e.first < options.position_tolerance && e.second < options.rotation_tolerance;
  }
  bool within_bounds(const Eigen::VectorXd& v) const {
    return (v.array() >= bounds.lower.array()).all() && (v.array() <= bounds.upper.array()).all();
  }
  // Revolute joints repeat every 2π: move each value into the bounds when a turn does that.
  Eigen::VectorXd wrap_into_bounds(Eigen::VectorXd v) const {
    for (int k = 0; k < v.size(); ++k) {
      while (v[k] > bounds.upper[k] && v[k] - 2 * M_PI >= bounds.lower[k]) v[k] -= 2 * M_PI;
      while (v[k] < bounds.lower[k] && v[k] + 2 * M_PI <= bounds.upper[k]) v[k] += 2 * M_PI;
    }
    return v;
  }
};

IkSolver::IkSolver(std::shared_ptr<const RobotModel> model, const Eigen::Isometry3d& base, JointBounds bounds,
                   IkOptions options)
    : impl_(std::make_unique<Impl>()) {
  init_logging_once();
  Impl& m = *impl_;
  if (!model) throw std::invalid_argument("IkSolver: null robot model");
  const int n = model->dof();
  if (bounds.lower.size() != n || bounds.upper.size() != n)
    throw InputError("IkSolver(" + model->name() + "): expected " + std::to_string(n) + " bounds, got " +
                     std::to_string(bounds.lower.size()) + " lower and " + std::to_string(bounds.upper.size()) +
                     " upper");
  m.model = std::move(model);
  m.base = base;
  m.bounds = std::move(bounds);
  m.options = options;
  m.q = 0.5 * (m.bounds.lower + m.bounds.upper);
  m.problem = std::make_unique<ceres::Problem>();
  m.cost = new PoseCost(*m.model, m.base, options.rotation_weight);
  m.problem->AddResidualBlock(m.cost, nullptr, m.q.data());
  m.set_bounded(true);

  // ‖R − R_t‖_F ≈ √2·θ: stop when both parts are 100× below their tolerance.
  const double r_stop = 0.01 * std::min(options.position_tolerance,
                                        std::sqrt(2.0) * options.rotation_weight * options.rotation_tolerance);
  m.stop = std::make_unique<StopWhenSmall>(0.5 * r_stop * r_stop);
  auto& so = m.solver_options;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.max_num_iterations = options.max_iterations;
  // A converging attempt cuts the cost by orders of magnitude per step; a relative decrease below 1e-6 means it is
  // stuck in a local minimum, and a restart is cheaper than crawling on.
  so.function_tolerance = 1e-6;
  so.gradient_tolerance = 1e-20;
  so.parameter_tolerance = 1e-16;
  so.num_threads = 1;
  so.callbacks.push_back(m.stop.get());
}

IkSolver::~IkSolver() = default;
IkSolver::IkSolver(IkSolver&&) noexcept = default;
IkSolver& IkSolver::operator=(IkSolver&&) noexcept = default;

const RobotModel& IkSolver::model() const { return *impl_->model; }
const JointBounds& IkSolver::bounds() const { return impl_->bounds; }
const Eigen::Isometry3d& IkSolver::base() const { return impl_->base; }
const IkOptions& IkSolver::options() const { return impl_->options; }

IkResult IkSolver::solve(const Eigen::Isometry3d& target, const JointRef& seed, std::uint64_t rng_seed) {
  Impl& m = *impl_;
  const RobotModel& model = *m.model;
  const int n = model.dof();
  if (seed.size() != n)
    throw std::invalid_argument("IkSolver::solve(" + model.name() + "): expected a seed of " + std::to_string(n) +
                                " joint values, got " + std::to_string(seed.size()));
  IkResult result;
  result.q = seed.cwiseMax(m.bounds.lower).cwiseMin(m.bounds.upper);
  std::tie(result.position_error, result.rotation_error) = pose_error(model, m.base, result.q, target);

  // Beyond the reach bound no configuration can get there: skip the solver.
  const double dist = (target.translation() - m.base * model.shoulder()).norm();
  if (dist > model.max_reach() + m.options.position_tolerance) return result;

  m.cost->set_target(target);
  std::mt19937_64 rng(rng_seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto random_in_bounds = [&] { return uniform_in(m.bounds, [&] { return unit(rng); }); };
  auto keep_if_better = [&](const std::pair<double, double>& e) {
    if (e.first + e.second < result.position_error + result.rotation_error) {
      result.q = m.q;
      std::tie(result.position_error, result.rotation_error) = e;
    }
  };

  m.set_bounded(true);
  Eigen::VectorXd start = result.q;
  const int total = 1 + m.options.perturbed_restarts + m.options.random_restarts;
  for (int a = 0; a < total; ++a) {
    if (a > 0 && a <= m.options.perturbed_restarts) {
      for (int k = 0; k < n; ++k) start[k] += m.options.perturbation * (2.0 * unit(rng) - 1.0);
      start = start.cwiseMax(m.bounds.lower).cwiseMin(m.bounds.upper);
    } else if (a > m.options.perturbed_restarts) {
      start = random_in_bounds();
    }
    const auto e = m.attempt(start, target);
    ++result.attempts;
    // Ceres keeps q inside the bounds; the check guards the contract against rounding at the bound.
    if (m.within_tolerance(e) && m.within_bounds(m.q)) {
      result.status = IkStatus::Solved;
      result.q = m.q;
      std::tie(result.position_error, result.rotation_error) = e;
      return result;
    }
    keep_if_better(e);
  }
  if (!m.options.diagnose_joint_limits) return result;

  // Unbounded: from the seed, from the best bounded point, then a few random starts.
  m.set_bounded(false);
  const Eigen::VectorXd best = result.q;
  constexpr int kFreeAttempts = 6;
  for (int a = 0; a < kFreeAttempts; ++a) {
    const Eigen::VectorXd s = a == 0 ? Eigen::VectorXd(seed) : a == 1 ? best : random_in_bounds();
    const auto e = m.attempt(s, target);
    ++result.attempts;
    if (!m.within_tolerance(e)) continue;
    const Eigen::VectorXd free_q = m.q;
    const Eigen::VectorXd wrapped = m.wrap_into_bounds(free_q);
    const auto ew = pose_error(model, m.base, wrapped, target);
    if (m.within_bounds(wrapped) && m.within_tolerance(ew)) {
      result.status = IkStatus::Solved;
      result.q = wrapped;
      std::tie(result.position_error, result.rotation_error) = ew;
    } else {
      result.status = IkStatus::JointLimits;
      result.q = free_q;
      std::tie(result.position_error, result.rotation_error) = e;
    }
    break;
  }
  m.set_bounded(true);
  return result;
}

}  // namespace tandem::planner
