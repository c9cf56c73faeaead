#pragma once
#include <memory>

#include "tandem/planner/robot.h"

namespace tandem::sim {

/// A Simbody multibody model of one arm (a pin mobilizer per joint), built from a planner::RobotModel and placed at
/// a world base pose (metres, radians). Owns its Simbody system; not shared between threads.
class ArmModel {
 public:
  ArmModel(std::shared_ptr<const planner::RobotModel> robot, const Eigen::Isometry3d& base);
  ~ArmModel();
  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;

  int dof() const;
  /// World pose of every joint frame (after its rotation) at configuration q, computed by Simbody.
  std::vector<Eigen::Isometry3d> joint_poses(const planner::JointRef& q);
  /// World pose of the chain's tip frame at q, computed by Simbody.
  Eigen::Isometry3d tip_pose(const planner::JointRef& q);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tandem::sim
