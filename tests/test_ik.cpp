// IK on random reachable poses (built-in Panda always, UR5e with the shared assets), typed failures, limit rules,
// and one solver per thread over a shared model.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <thread>

#include "tandem/planner/error.h"
#include "tandem/planner/robot/ik.h"
#include "tandem/planner/paths.h"
#include "test_helpers.h"

using namespace tandem::planner;

namespace {

const double kPi = std::acos(-1.0);

Eigen::Isometry3d arm_base(double x, double y) {
  return Eigen::Translation3d(x, y, 0) * Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ());
}

Eigen::VectorXd random_in(const JointBounds& b, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::VectorXd q(b.lower.size());
  for (int k = 0; k < q.size(); ++k) q[k] = b.lower[k] + u(rng) * (b.upper[k] - b.lower[k]);
  return q;
}

// Solves `n` targets from FK of random joint vectors (fixed seed) and checks every claimed solution with FK here.
void check_random_targets(const std::shared_ptr<const RobotModel>& model, const Eigen::Isometry3d& base,
                          const Eigen::VectorXd& rest, int n) {
  const JointBounds bounds = joint_bounds(*model);
  IkSolver solver(model, base, bounds);
  std::mt19937_64 rng(12345);
  int solved = 0;
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d target = model->tip_pose(random_in(bounds, rng), base);
    const auto t0 = std::chrono::steady_clock::now();
    const IkResult r = solver.solve(target, rest, static_cast<std::uint64_t>(i));
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (r.status != IkStatus::Solved) continue;
    ++solved;
    const Eigen::Isometry3d got = model->tip_pose(r.q, base);
    const double pos = (got.translation() - target.translation()).norm();
    const Eigen::AngleAxisd rot(got.linear().transpose() * target.linear());
    EXPECT_LT(pos, 1e-6) << "target " << i;
    EXPECT_LT(std::abs(rot.angle()), 1e-6) << "target " << i;
    EXPECT_NEAR(r.position_error, pos, 1e-9);
    EXPECT_TRUE((r.q.array() >= bounds.lower.array()).all() && (r.q.array() <= bounds.upper.array()).all())
        << "target " << i << " q " << r.q.transpose();
    EXPECT_GE(r.attempts, 1);
  }
  std::nth_element(ms.begin(), ms.begin() + n / 2, ms.end());
  std::cout << model->name() << ": solved " << solved << "/" << n << ", median " << ms[n / 2] << " ms\n";
  EXPECT_GE(solved, static_cast<int>(std::ceil(0.99 * n)));
}

Eigen::VectorXd panda_rest() {
  Eigen::VectorXd q(7);
  q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  return q;
}

}  // namespace

TEST(Ik, BuiltinPandaRandomReachablePoses) {
  check_random_targets(RobotModel::builtin_panda(), arm_base(0.45, 0.2), panda_rest(), 1000);
}

TEST(Ik, Ur5eRandomReachablePoses) {
  TANDEM_REQUIRE_ASSET(urdf, "ur5e/ur5e.urdf");
  const auto model = RobotModel::from_urdf({urdf, "base_link", "ee_link", 0.01, 0.01, false});
  Eigen::VectorXd rest(6);
  rest << 0, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0;
  check_random_targets(model, arm_base(0.45, 0.25), rest, 1000);
}

TEST(Ik, FarTargetIsUnreachableWithoutSolving) {
  const auto model = RobotModel::builtin_panda();
  IkSolver solver(model, arm_base(0.45, 0.2), joint_bounds(*model));
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = Eigen::Vector3d(3.45, 0.2, 0.3);
  const IkResult r = solver.solve(target, panda_rest(), 1);
  EXPECT_EQ(r.status, IkStatus::Unreachable);
  EXPECT_EQ(r.attempts, 0);
  EXPECT_GT(r.position_error, 2.0);
  // Within the reach bound but still out of reach for the real chain: the solver runs and reports Unreachable.
  target.translation() =
      model->shoulder() + Eigen::Vector3d(0.45, 0.2, 0) + Eigen::Vector3d(0, 0, 0.99 * model->max_reach());
  IkOptions quick;
  quick.random_restarts = 2;
  IkSolver quick_solver(model, arm_base(0.45, 0.2), joint_bounds(*model), quick);
  target.linear() = Eigen::Matrix3d(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()));  // pointing down, at the top
  const IkResult r2 = quick_solver.solve(target, panda_rest(), 2);
  EXPECT_EQ(r2.status, IkStatus::Unreachable) << to_string(r2.status);
  EXPECT_GT(r2.attempts, 0);
}

TEST(Ik, TargetOnlyOutsideBoundsReportsJointLimits) {
  const auto model = RobotModel::builtin_panda();
  const Eigen::Isometry3d base = arm_base(0.45, 0.2);
  // Bounds: a small box around the rest pose. Target: FK of a configuration far from it (other elbow, wrist).
  JointBounds narrow{panda_rest().array() - 0.05, panda_rest().array() + 0.05};
  Eigen::VectorXd far(7);
  far << 1.0, 0.5, -0.5, -1.5, 0.8, 2.0, -1.0;
  const Eigen::Isometry3d target = model->tip_pose(far, base);
  IkSolver solver(model, base, narrow);
  const IkResult r = solver.solve(target, panda_rest(), 3);
  EXPECT_EQ(r.status, IkStatus::JointLimits) << to_string(r.status);
  EXPECT_LT(r.position_error, 1e-6);
  EXPECT_LT(r.rotation_error, 1e-6);
  EXPECT_FALSE((r.q.array() >= narrow.lower.array()).all() && (r.q.array() <= narrow.upper.array()).all());
  const auto [pos, rot] = pose_error(*model, base, r.q, target);
  EXPECT_LT(pos, 1e-6);
  EXPECT_LT(rot, 1e-6);
  // Without the diagnosis the same query is just Unreachable.
  IkOptions plain;
  plain.diagnose_joint_limits = false;
  IkSolver plain_solver(model, base, narrow, plain);
  EXPECT_EQ(plain_solver.solve(target, panda_rest(), 3).status, IkStatus::Unreachable);
}

TEST(Ik, LimitRulesShrinkAndClampJointOne) {
  const auto model = RobotModel::builtin_panda();
  const JointBounds plain = joint_bounds(*model);
  LimitRules move;
  move.reduced_limit = 0.1;
  move.joint1_max = 0.5;
  const JointBounds m = joint_bounds(*model, move);
  for (int k = 1; k < 7; ++k) {
    const double range = plain.upper[k] - plain.lower[k];
    EXPECT_NEAR(m.lower[k], plain.lower[k] + 0.1 * range, 1e-12);
    EXPECT_NEAR(m.upper[k], plain.upper[k] - 0.1 * range, 1e-12);
  }
  EXPECT_DOUBLE_EQ(m.upper[0], 0.5);
  EXPECT_NEAR(m.lower[0], -2.8973 + 0.1 * 2 * 2.8973, 1e-12);
  LimitRules hold;
  hold.joint1_min = -0.5;
  const JointBounds h = joint_bounds(*model, hold);
  EXPECT_DOUBLE_EQ(h.lower[0], -0.5);
  EXPECT_DOUBLE_EQ(h.upper[0], 2.8973);
  LimitRules bad;
  bad.reduced_limit = 0.6;
  EXPECT_THROW(joint_bounds(*model, bad), InputError);
}

TEST(Ik, OneSolverPerThreadGivesTheSerialResults) {
  const auto model = RobotModel::builtin_panda();
  const Eigen::Isometry3d base = arm_base(-0.45, 0.2);
  const JointBounds bounds = joint_bounds(*model);
  std::mt19937_64 rng(99);
  std::vector<Eigen::Isometry3d> targets;
  for (int i = 0; i < 100; ++i) targets.push_back(model->tip_pose(random_in(bounds, rng), base));
  auto run = [&](int begin, int end, std::vector<Eigen::VectorXd>& out) {
    IkSolver solver(model, base, bounds);
    for (int i = begin; i < end; ++i) out[i] = solver.solve(targets[i], panda_rest(), i).q;
  };
  std::vector<Eigen::VectorXd> serial(100), parallel(100);
  run(0, 100, serial);
  std::thread a([&] { run(0, 50, parallel); });
  std::thread b([&] { run(50, 100, parallel); });
  a.join();
  b.join();
  for (int i = 0; i < 100; ++i) EXPECT_EQ(serial[i], parallel[i]) << i;
}
