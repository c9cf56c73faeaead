#pragma once
// Insertion scenes built in memory for the insertion and learning tests: a square peg above a block with a clearance
// hole, as one insertion task with a Panda-like task-space inertia.
#include <memory>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/sim/insertion.h"

namespace tandem::test {

using namespace tandem::planner;
using namespace tandem::sim;

inline Box peg_box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

// A peg (10 × 10 × 30 mm) above a block with a 10.5 mm square hole 20 mm deep (0.25 mm per side), both ids in an
// in-memory assembly, and the insertion task of the peg moving straight down into it, `lateral` off the hole's axis.
struct PegScene {
  Assembly assembly;
  Workcell workcell = load_workcell("panda");
  InsertionTask task;
  std::shared_ptr<const InsertionScene> scene;

  explicit PegScene(double lateral, InsertionSettings settings = {}) {
    Part socket;
    socket.id = "socket";
    socket.mesh = rectilinear_solid({peg_box(0, 0, 0, 0.04, 0.04, 0.03)}, {peg_box(0.01475, 0.01475, 0.01, 0.02525, 0.02525, 0.031)});
    Part peg;
    peg.id = "peg";
    peg.mesh = rectilinear_solid({peg_box(0.015, 0.015, 0.01, 0.025, 0.025, 0.04)});
    assembly.parts = {peg, socket};
    task.plug = "peg";
    task.socket = {"socket"};
    Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
    offset.translation() = Eigen::Vector3d(lateral, 0, 0);
    task.plug_goal = offset;
    task.plug_start = offset;
    task.plug_start.translation().z() += 0.025;  // 5 mm above the hole's mouth
    // Grasped at its top from above: the gripper's z axis down, fingers opening along y.
    const Eigen::Vector3d top(0.02, 0.02, 0.04);
    Eigen::Isometry3d gripper = Eigen::Isometry3d::Identity();
    gripper.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    task.opening = 0.125;  // a 10 mm gap
    gripper.translation() = top + Eigen::Vector3d(0, 0, 0.005) - gripper.linear() * workcell.move().gripper.grasp_centre(task.opening);
    task.gripper_in_plug = gripper;
    task.fingertip = gripper * workcell.move().gripper.grasp_centre(task.opening);
    task.reference = Eigen::Vector3d(0.02, 0.02, 0.025);
    task.frame = PathFrame::make(task.plug_start * task.reference, task.plug_goal * task.reference);
    // A task-space inertia like the Panda's near its workspace centre.
    task.inertia = Matrix6d::Zero();
    task.inertia.diagonal() << 3, 3, 3, 0.05, 0.05, 0.03;
    task.table_z = -1.0;
    settings.socket_noise = 0.0;
    SerialExecutor serial;
    scene = std::make_shared<const InsertionScene>(assembly, workcell, std::vector<InsertionTask>{task}, settings, serial);
  }
};

}  // namespace tandem::test
