// Simbody's kinematics of the arm model against the planner's FK: two independent compositions of the same joints.
#include <gtest/gtest.h>

#include <random>

#include "test_helpers.h"
#include "tandem/planner/robot.h"
#include "tandem/sim/arm_model.h"

using namespace tandem::planner;

namespace {
void expect_same_kinematics(const std::shared_ptr<const RobotModel>& robot) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(0.45, 0.20, 0.0);
  base.linear() = rpy_rotation(0, 0, -M_PI / 2);
  tandem::sim::ArmModel sim(robot, base);
  ASSERT_EQ(sim.dof(), robot->dof());
  std::mt19937_64 rng(42);
  const Eigen::VectorXd lo = robot->lower_limits(), hi = robot->upper_limits();
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q(robot->dof());
    for (int i = 0; i < q.size(); ++i) q[i] = std::uniform_real_distribution<double>(lo[i], hi[i])(rng);
    const ChainPoses fk = robot->forward(q, base);
    const auto joints = sim.joint_poses(q);
    for (int i = 0; i < robot->dof(); ++i) {
      EXPECT_LT((fk.joints[i].translation() - joints[i].translation()).norm(), 1e-9) << robot->name() << " joint " << i;
      EXPECT_LT(rotation_angle_between(fk.joints[i].rotation(), joints[i].rotation()), 1e-9);
    }
    const Eigen::Isometry3d tip = sim.tip_pose(q);
    EXPECT_LT((fk.tip.translation() - tip.translation()).norm(), 1e-9) << robot->name();
    EXPECT_LT(rotation_angle_between(fk.tip.rotation(), tip.rotation()), 1e-9);
  }
}
}  // namespace

TEST(SimArmModel, BuiltinPandaMatchesPlannerFk) { expect_same_kinematics(RobotModel::builtin_panda()); }

TEST(SimArmModel, UrdfArmsMatchPlannerFk) {
  TANDEM_REQUIRE_ASSET(panda, "panda/panda.urdf");
  TANDEM_REQUIRE_ASSET(ur5e, "ur5e/ur5e.urdf");
  TANDEM_REQUIRE_ASSET(xarm7, "xarm7/xarm7.urdf");
  expect_same_kinematics(RobotModel::from_urdf({panda, "panda_link0", "panda_link8", 1.0, 0.01, false}));
  expect_same_kinematics(RobotModel::from_urdf({ur5e, "base_link", "ee_link", 0.01, 0.01, false}));
  expect_same_kinematics(RobotModel::from_urdf({xarm7, "linkbase", "link7", 1.0, 0.01, false}));
}

TEST(SimArmModel, WrongJointCountIsRefused) {
  tandem::sim::ArmModel sim(RobotModel::builtin_panda(), Eigen::Isometry3d::Identity());
  EXPECT_THROW(sim.tip_pose(Eigen::VectorXd::Zero(3)), std::exception);
}
