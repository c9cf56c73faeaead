#pragma once
// The trajectory a verified arm motion consists of. Mirrors what the motion stage writes per task in motion.json
// (ROS 2 trajectory_msgs/JointTrajectory fields, sampled at a fixed rate, plus the arm, the gripper opening and the
// part in the gripper), so reading motion.json into it is a field-by-field copy.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "tandem/planner/robot/workcell.h"

namespace tandem::sim {

/// A joint trajectory as ROS 2 trajectory_msgs/JointTrajectory carries it: joint names and, per sample, the time from
/// the start (s, increasing), positions (rad), velocities (rad/s) and accelerations (rad/s²).
struct JointTrajectory {
  std::vector<std::string> joint_names;
  std::vector<double> times;
  std::vector<Eigen::VectorXd> positions, velocities, accelerations;

  std::size_t size() const { return times.size(); }
  double duration() const { return times.empty() ? 0.0 : times.back() - times.front(); }
  /// Throws InputError naming `where`, the sample and the field when the trajectory has fewer than two samples,
  /// the fields disagree in size, the times do not increase or a value is not finite.
  void validate(const std::string& where) const;
};

/// A part in the gripper: its id and the pose of its mesh frame (the assembly frame) in the gripper frame, metres.
struct HeldPart {
  std::string id;
  Eigen::Isometry3d in_gripper = Eigen::Isometry3d::Identity();
};

/// One arm motion to verify: which arm moves, what kind of motion it is (the motion stage's kind: transit,
/// transfer, insert, retract, switch, ...), the gripper opening ratio, the part it carries and its trajectory. The
/// other arm stands still.
struct ArmTask {
  planner::ArmRole arm = planner::ArmRole::Move;
  std::string kind;
  double gripper_ratio = planner::kOpenRatioRest;
  std::optional<HeldPart> held;
  JointTrajectory trajectory;
};

/// A rest-to-rest trajectory through `waypoints` (rad): per segment the minimum-jerk polynomial, its duration the
/// shortest multiple of 1/rate seconds keeping every joint within `velocity_fraction` of its velocity limit and
/// below `max_acceleration` (rad/s²), sampled at `rate` Hz. A stand-in for motion.json in tests and benchmarks.
JointTrajectory rest_to_rest(const planner::RobotModel& robot, const std::vector<Eigen::VectorXd>& waypoints,
                             double velocity_fraction, double max_acceleration, double rate = 100.0);

/// The same path `factor` times faster: times ÷ factor, velocities × factor, accelerations × factor².
JointTrajectory retimed(const JointTrajectory& trajectory, double factor);

}  // namespace tandem::sim
