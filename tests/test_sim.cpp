// The Simbody arm model against the planner's kinematics and an independent gravity computation, the mass
// properties of meshes and grippers, and trajectory verification (computed-torque tracking under gravity).
#include <gtest/gtest.h>

#include <mutex>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/planner/random.h"
#include "tandem/planner/robot/robot.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/sim/arm_model.h"
#include "tandem/sim/mass.h"
#include "tandem/sim/tracking.h"
#include "test_helpers.h"

using namespace tandem::planner;
using namespace tandem::sim;

namespace {

Eigen::VectorXd random_q(const RobotModel& robot, SplitMix& rng) {
  Eigen::VectorXd q(robot.dof());
  for (int i = 0; i < q.size(); ++i) {
    const auto& j = robot.joints()[static_cast<std::size_t>(i)];
    q[i] = j.lower + rng.uniform() * (j.upper - j.lower);
  }
  return q;
}

void expect_same_kinematics(const std::shared_ptr<const RobotModel>& robot) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(0.45, 0.20, 0.0);
  base.linear() = rpy_rotation(0, 0, -M_PI / 2);
  ArmModel sim(robot, base);
  ASSERT_EQ(sim.dof(), robot->dof());
  SplitMix rng(42);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = random_q(*robot, rng);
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

// A cube part with its mesh in the assembly frame, as an Assembly of one part.
Assembly one_part_assembly(const std::string& id, double side) {
  Assembly a;
  Part p;
  p.id = id;
  p.mesh = rectilinear_solid({{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(side, side, side)}});
  p.stats = compute_stats(p.mesh);
  p.bvh = build_bvh(p.mesh);
  a.parts.push_back(std::move(p));
  return a;
}

const Workcell& panda_workcell() {
  static const Workcell w = load_workcell("panda");
  return w;
}

// Rest → a reaching pose → a second pose → rest, for the move arm of the Panda workcell, at half the velocity limits.
ArmTask smooth_task(const Workcell& w) {
  const Arm& arm = w.move();
  Eigen::VectorXd a = arm.rest, b = arm.rest;
  a[0] += 0.4, a[1] += 0.5, a[3] += 0.6, a[5] -= 0.3;
  b[0] -= 0.3, b[2] += 0.5, b[4] += 0.8, b[6] -= 0.7;
  ArmTask t;
  t.arm = ArmRole::Move;
  t.kind = "transfer";
  t.trajectory = rest_to_rest(*arm.robot, {arm.rest, a, b, arm.rest}, 0.5, 2.0);
  return t;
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
  ArmModel sim(RobotModel::builtin_panda(), Eigen::Isometry3d::Identity());
  EXPECT_THROW(sim.tip_pose(Eigen::VectorXd::Zero(3)), std::exception);
}

// Static joint torques from Simbody's inverse dynamics against the principle of virtual work written on the planner's
// FK: τ_k = −Σ_{bodies b moved by joint k} m_b·g · (a_k × (c_b − o_k)), a_k the world joint axis, o_k its origin,
// c_b the body's world centre of mass. With a flange load, so the welded bodies count too.
TEST(SimArmModel, GravityTorquesMatchVirtualWork) {
  const Workcell& w = panda_workcell();
  const Arm& arm = w.move();
  const RobotModel& robot = *arm.robot;
  const FlangeLoad hand{"hand", gripper_inertial(arm)};
  ArmModel sim(arm.robot, arm.base, {hand});
  EXPECT_NEAR(sim.moving_mass(), 16.062 + 0.73, 0.01);
  SplitMix rng(7);
  const Eigen::Vector3d g(0, 0, -kGravity);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_q(robot, rng);
    const ChainPoses fk = robot.forward(q, arm.base);
    std::vector<std::pair<double, Eigen::Vector3d>> bodies;  // (mass, world centre), body b moved by joints 0..b
    for (int b = 0; b < robot.dof(); ++b)
      bodies.emplace_back(robot.body_inertial(b).mass, fk.joints[b] * robot.body_inertial(b).com);
    bodies.emplace_back(hand.inertial.mass, fk.tip * hand.inertial.com);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(robot.dof());
    const Eigen::VectorXd tau = sim.inverse_dynamics(q, zero, zero);
    for (int k = 0; k < robot.dof(); ++k) {
      const Eigen::Vector3d a = fk.joints[k].linear() * robot.joints()[k].axis, o = fk.joints[k].translation();
      double want = 0;
      for (std::size_t b = static_cast<std::size_t>(k); b < bodies.size(); ++b)
        want -= bodies[b].first * g.dot(a.cross(bodies[b].second - o));
      EXPECT_NEAR(tau[k], want, 1e-9) << "joint " << k << " trial " << trial;
    }
  }
}

// A 2 cm PLA cube: mass ρ·a³, centre at its middle, inertia m·a²/6 about every axis through it.
TEST(SimMass, SolidCubeInertia) {
  const double a = 0.02;
  const Assembly cube = one_part_assembly("cube", a);
  const Inertial in = solid_inertial(cube.parts[0].mesh, kPlaDensity);
  EXPECT_NEAR(in.mass, kPlaDensity * a * a * a, 1e-12);
  EXPECT_NEAR((in.com - Eigen::Vector3d::Constant(a / 2)).norm(), 0, 1e-12);
  const double i = in.mass * a * a / 6;
  EXPECT_NEAR((in.inertia - i * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0, 1e-15);
  TriMesh flipped = cube.parts[0].mesh;
  flip_faces(flipped);
  EXPECT_THROW(solid_inertial(flipped, kPlaDensity), InputError);
}

TEST(SimMass, PandaHandIsFrankasDatasheetMass) {
  const Inertial hand = gripper_inertial(panda_workcell().move());
  EXPECT_DOUBLE_EQ(hand.mass, 0.73);
  EXPECT_EQ(hand.problem(), "");
}

// The held part rides in the gripper: its mass is the mesh volume × density, its centre where the grasp puts it.
TEST(SimTracking, HeldPartLoadSitsWhereTheGraspPutsIt) {
  const Workcell& w = panda_workcell();
  const Assembly cube = one_part_assembly("cube", 0.03);
  tandem::sim::HeldPart held{"cube", Eigen::Isometry3d::Identity()};
  held.in_gripper.translation() = Eigen::Vector3d(-0.015, -0.015, 0.1124 - 0.015);  // cube centre at the grasp centre
  const auto loads = task_loads(w.move(), held, cube, kPlaDensity);
  ASSERT_EQ(loads.size(), 2u);
  EXPECT_NEAR(loads[1].inertial.mass, kPlaDensity * 2.7e-5, 1e-12);
  const Eigen::Isometry3d flange_from_gripper = w.move().gripper_pose(Eigen::Isometry3d::Identity());
  EXPECT_NEAR((loads[1].inertial.com - flange_from_gripper * Eigen::Vector3d(0, 0, 0.1124)).norm(), 0, 1e-12);
  held.id = "nope";
  EXPECT_THROW(task_loads(w.move(), held, cube, kPlaDensity), InputError);
}

TEST(SimTracking, SmoothTrajectoryWithinLimitsPasses) {
  const Workcell& w = panda_workcell();
  const Assembly cube = one_part_assembly("cube", 0.03);
  ArmTask task = smooth_task(w);
  task.held = tandem::sim::HeldPart{"cube", Eigen::Isometry3d::Identity()};
  task.held->in_gripper.translation() = Eigen::Vector3d(-0.015, -0.015, 0.097);
  CancelToken cancel;
  const TaskReport r = verify_task(0, task, w, cube, {}, nullptr, cancel);
  EXPECT_TRUE(r.pass) << r.reason;
  EXPECT_EQ(r.reason, "");
  EXPECT_LT(r.max_tracking_error, 1e-3);
  EXPECT_GT(r.max_torque_ratio, 0.05);  // gravity alone needs a good part of the shoulder torques
  EXPECT_LE(r.max_torque_ratio, 1.0);
  EXPECT_GT(r.max_velocity_ratio, 0.3);  // the profile runs at up to half the limits
  EXPECT_LE(r.max_velocity_ratio, 0.51);
  EXPECT_NEAR(r.duration, task.trajectory.duration(), 1e-12);
  EXPECT_GE(r.samples, static_cast<std::size_t>(r.duration / 0.01));
  EXPECT_NEAR(r.payload_kg, 0.73 + kPlaDensity * 2.7e-5, 1e-9);
}

TEST(SimTracking, FiveTimesFasterFailsOnTorqueOrVelocity) {
  const Workcell& w = panda_workcell();
  ArmTask task = smooth_task(w);
  task.trajectory = retimed(task.trajectory, 5.0);
  CancelToken cancel;
  const TaskReport r = verify_task(3, task, w, Assembly{}, {}, nullptr, cancel);
  EXPECT_FALSE(r.pass);
  EXPECT_EQ(r.index, 3u);
  EXPECT_TRUE(r.reason.find("torque") != std::string::npos || r.reason.find("velocity") != std::string::npos)
      << r.reason;
  EXPECT_GT(std::max(r.max_torque_ratio, r.max_velocity_ratio), 1.0);
}

TEST(SimTracking, JointJumpFailsTracking) {
  const Workcell& w = panda_workcell();
  ArmTask task = smooth_task(w);
  // Positions jump 0.2 rad on joint 2 from the middle sample on; velocities and accelerations say nothing of it.
  for (std::size_t i = task.trajectory.size() / 2; i < task.trajectory.size(); ++i)
    task.trajectory.positions[i][1] += 0.2;
  CancelToken cancel;
  const TaskReport r = verify_task(0, task, w, Assembly{}, {}, nullptr, cancel);
  EXPECT_FALSE(r.pass);
  EXPECT_NE(r.reason.find("tracking"), std::string::npos) << r.reason;
  EXPECT_GT(r.max_tracking_error, 0.01);
  EXPECT_EQ(r.tracking_joint, 1);
}

TEST(SimTracking, MalformedTrajectoryIsRefusedNamingTheTask) {
  const Workcell& w = panda_workcell();
  ArmTask task = smooth_task(w);
  task.trajectory.velocities.pop_back();
  CancelToken cancel;
  try {
    verify_task(4, task, w, Assembly{}, {}, nullptr, cancel);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("task 4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("velocities"), std::string::npos) << e.what();
  }
  task = smooth_task(w);
  task.trajectory.joint_names[2] = "elbow";
  EXPECT_THROW(verify_task(0, task, w, Assembly{}, {}, nullptr, cancel), InputError);
}

namespace {
// The plane z = `floor` as a scene: the flange (planner FK of the simulated q) touches it below.
class FloorScene : public SceneCheck {
 public:
  FloorScene(const Arm& arm, double floor) : arm_(arm), floor_(floor) {}
  SceneContact contact(std::size_t, double t, const Eigen::VectorXd& q) const override {
    const std::lock_guard<std::mutex> lock(mutex_);
    times_.push_back(t);
    if (arm_.robot->tip_pose(q, arm_.base).translation().z() > floor_) return {};
    return {"flange", "floor"};
  }
  std::vector<double> times() const { return times_; }

 private:
  const Arm& arm_;
  double floor_;
  mutable std::mutex mutex_;
  mutable std::vector<double> times_;
};
}  // namespace

// The hook sees simulated configurations at most 10 ms apart over the whole task; a contact fails the task naming
// the bodies and the time of the first one.
TEST(SimTracking, SceneCheckSeesSimulatedConfigurationsEvery10ms) {
  const Workcell& w = panda_workcell();
  ArmTask task = smooth_task(w);
  CancelToken cancel;
  double lowest = 1e9;
  for (const auto& q : task.trajectory.positions)
    lowest = std::min(lowest, w.move().robot->tip_pose(q, w.move().base).translation().z());
  const FloorScene clear(w.move(), lowest - 0.05);
  const TaskReport ok = verify_task(0, task, w, Assembly{}, {}, &clear, cancel);
  EXPECT_TRUE(ok.pass) << ok.reason;
  EXPECT_EQ(ok.contacts_outside_windows, 0u);
  const auto times = clear.times();
  ASSERT_EQ(times.size(), ok.samples);
  EXPECT_EQ(ok.scene_checked, ok.samples);
  EXPECT_EQ(times.front(), 0.0);
  EXPECT_NEAR(times.back(), task.trajectory.duration(), 1e-9);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_LE(times[i] - times[i - 1], 0.01 + 1e-9);

  const FloorScene touching(w.move(), lowest + 0.01);
  const TaskReport hit = verify_task(0, task, w, Assembly{}, {}, &touching, cancel);
  EXPECT_FALSE(hit.pass);
  EXPECT_GT(hit.contacts_outside_windows, 0u);
  EXPECT_LT(hit.contacts_outside_windows, hit.scene_checked);
  EXPECT_EQ(hit.first_contact, "flange and floor");
  EXPECT_NE(hit.reason.find("collision: flange and floor at t = "), std::string::npos) << hit.reason;
}

TEST(SimTracking, VerdictsIdenticalForOneAndTwoWorkers) {
  const Workcell& w = panda_workcell();
  std::vector<ArmTask> tasks{smooth_task(w), smooth_task(w), smooth_task(w)};
  tasks[1].trajectory = retimed(tasks[1].trajectory, 5.0);
  tasks[2].arm = ArmRole::Hold;
  tasks[2].trajectory = rest_to_rest(*w.hold().robot, {w.hold().rest, tasks[0].trajectory.positions[300]}, 0.6, 3);
  CancelToken cancel;
  SerialExecutor one;
  ThreadPoolExecutor two(2);
  const auto a = verify_tasks(tasks, w, Assembly{}, {}, nullptr, one, cancel);
  const auto b = verify_tasks(tasks, w, Assembly{}, {}, nullptr, two, cancel);
  ASSERT_EQ(a.size(), 3u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].index, i);
    EXPECT_EQ(a[i].pass, b[i].pass);
    EXPECT_EQ(a[i].reason, b[i].reason);
    EXPECT_EQ(a[i].max_tracking_error, b[i].max_tracking_error);
    EXPECT_EQ(a[i].max_torque_ratio, b[i].max_torque_ratio);
    EXPECT_EQ(a[i].max_velocity_ratio, b[i].max_velocity_ratio);
  }
  EXPECT_TRUE(a[0].pass);
  EXPECT_FALSE(a[1].pass);
}
