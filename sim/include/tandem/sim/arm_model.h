#pragma once
#include <memory>
#include <string>
#include <vector>

#include "tandem/planner/robot/robot.h"

namespace tandem::sim {

/// A rigid body welded to an arm's flange (the robot's tip frame): a gripper, an F/T sensor, a held part; its mass
/// properties in the flange frame (kg, m, kg·m²).
struct FlangeLoad {
  std::string name;
  planner::Inertial inertial;
};

/// Standard gravity, m/s², along world −z.
constexpr double kGravity = 9.80665;

/// A Simbody multibody model of one arm (a pin mobilizer per joint carrying the robot model's link inertials, and a
/// weld per flange load) placed at a world base pose (metres, radians), under gravity along world −z. Owns its
/// Simbody system; not shared between threads.
class ArmModel {
 public:
  ArmModel(std::shared_ptr<const planner::RobotModel> robot, const Eigen::Isometry3d& base,
           std::vector<FlangeLoad> loads = {});
  ~ArmModel();
  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;

  int dof() const;
  /// World pose of every joint frame (after its rotation) at configuration q, computed by Simbody.
  std::vector<Eigen::Isometry3d> joint_poses(const planner::JointRef& q);
  /// World pose of the chain's tip frame at q, computed by Simbody.
  Eigen::Isometry3d tip_pose(const planner::JointRef& q);
  /// Joint torques (N·m) that give accelerations qdd (rad/s²) at positions q and velocities qd under gravity:
  /// Simbody's inverse dynamics, M(q)·qdd + C(q, qd) + g(q).
  Eigen::VectorXd inverse_dynamics(const planner::JointRef& q, const planner::JointRef& qd,
                                   const planner::JointRef& qdd);
  /// The task-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹ at q of the frame at `point` (flange frame, m) with world axes: 6×6,
  /// [linear; angular] (kg, kg·m, kg·m²), M with `armature` (kg·m²) added to each joint's diagonal. Throws
  /// InputError when J M⁻¹ Jᵀ is singular (fewer than 6 joints, or a singular configuration).
  Eigen::Matrix<double, 6, 6> task_space_inertia(const planner::JointRef& q, const Eigen::Vector3d& point,
                                                 double armature = 0.0);
  /// Total mass moved by the joints, links and flange loads, kg.
  double moving_mass() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tandem::sim
