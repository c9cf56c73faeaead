#pragma once
// Trajectory verification: each arm task simulated in Simbody under gravity, driven by a computed-torque controller
// (inverse dynamics of the same model + PD on the tracking error) that follows the time-parameterised trajectory;
// the joint torques are clamped at the URDF effort limits as the motors would be. Measured per task: the tracking
// error, the commanded torque against the effort limit, the joint speed against the velocity limit and, through a
// SceneCheck, contacts of the simulated (not the planned) configurations with the scene.
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/motion/scene_check.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/sim/arm_model.h"
#include "tandem/sim/mass.h"
#include "tandem/sim/trajectory.h"

namespace tandem::sim {

/// Settings of trajectory verification.
struct TrackingOptions {
  double tolerance = 1e-3;        ///< largest joint tracking error that passes, rad
  double bandwidth = 40.0;        ///< natural frequency of the critically damped PD error dynamics, rad/s
  double step = 5e-3;             ///< fixed integration step (Runge-Kutta-Merson), s
  double sample_interval = 0.01;  ///< measured (and scene-checked) configurations are at most this far apart, s
  double density = kPlaDensity;   ///< held parts' density, kg/m³
};

/// The motion stage's collision scene, asked about simulated configurations. Implementations must allow concurrent
/// calls for different tasks (verify_tasks runs tasks in parallel).
class SceneCheck {
 public:
  virtual ~SceneCheck() = default;
  /// The first contact the task's contact windows do not allow between the moving arm (with its gripper and held
  /// part) at simulated configuration q (rad), t seconds into task `task` (its position in the verified list), and
  /// everything else in the scene; empty when none.
  virtual planner::SceneContact contact(std::size_t task, double t, const Eigen::VectorXd& q) const = 0;
};

/// What simulating one task measured. Times are seconds from the task's first sample; joints are indices into the
/// robot's joints (−1: none).
struct TaskReport {
  std::size_t index = 0;  ///< position of the task in the verified list
  std::string arm;        ///< "move" or "hold"
  std::string kind;       ///< the task's kind, as given
  bool pass = false;
  /// Empty when it passes; otherwise one clause per failed criterion, "; "-separated, each starting with its name:
  /// "tracking", "torque", "velocity" or "collision" (naming the two bodies and the time of the first contact).
  std::string reason;
  double duration = 0.0;            ///< simulated seconds
  std::size_t samples = 0;          ///< measured configurations
  double payload_kg = 0.0;          ///< gripper + held part
  double max_tracking_error = 0.0;  ///< rad
  int tracking_joint = -1;
  double tracking_time = 0.0;
  double max_torque_ratio = 0.0;  ///< commanded |τ| / effort limit
  int torque_joint = -1;
  double torque_time = 0.0;
  double max_velocity_ratio = 0.0;  ///< simulated |q̇| / velocity limit
  int velocity_joint = -1;
  double velocity_time = 0.0;
  std::size_t scene_checked = 0;             ///< configurations checked against the scene (0: no SceneCheck)
  std::size_t contacts_outside_windows = 0;  ///< of those, the ones with a contact the task's windows do not allow
  std::string first_contact;                 ///< its two bodies, "A and B"; empty when none
  double first_contact_time = 0.0;           ///< s
};

/// The rigid bodies an arm carries in a task, in its flange frame: the gripper and, when given, the held part (mass
/// from its mesh volume × `density`). Throws InputError when the held part is not in `assembly`.
std::vector<FlangeLoad> task_loads(const planner::Arm& arm, const std::optional<HeldPart>& held,
                                   const planner::Assembly& assembly, double density);

/// Simulates one task and measures it (index = `index`). Throws InputError naming the task when its trajectory is
/// malformed, its joints are not the arm's, or a joint lacks an effort or velocity limit; throws Cancelled.
TaskReport verify_task(std::size_t index, const ArmTask& task, const planner::Workcell& workcell,
                       const planner::Assembly& assembly, const TrackingOptions& options, const SceneCheck* scene,
                       const planner::CancelToken& cancel);

/// verify_task for every task, in parallel on `executor`; results by index (identical for any worker count).
std::vector<TaskReport> verify_tasks(const std::vector<ArmTask>& tasks, const planner::Workcell& workcell,
                                     const planner::Assembly& assembly, const TrackingOptions& options,
                                     const SceneCheck* scene, planner::Executor& executor,
                                     const planner::CancelToken& cancel);

}  // namespace tandem::sim
