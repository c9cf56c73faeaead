#pragma once
// Motion planning (Fabrica paper §3.5, SPEC.md §7): the dual-arm command script in assembly order — the hold arm
// picks the first part and holds it at the assembly; for every step the move arm picks its part from the fixture,
// carries it to the start of the reversed disassembly path, inserts it along that straight path, lets go and backs
// off, while the hold arm switches grasps (or takes over the part just inserted) where the sequence says so; both
// arms return to rest. Free motions are joint-space RRT-Connect queries (OMPL) on the FCL scene, approaches, lifts,
// insertions and retracts are straight Cartesian segments solved by IK, and every motion is time-parameterised
// within the joint limits (tandem/planner/motion/timing.h).
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/mesh.h"
#include "tandem/planner/grasps.h"
#include "tandem/planner/motion/timing.h"
#include "tandem/planner/precedence.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/planner/sequence.h"
#include "tandem/planner/status.h"

namespace tandem::planner {

/// Where the parts wait to be picked and what they wait on (from the fixture stage, adapted by the pipeline); world
/// frame, metres.
struct PickupScene {
  /// Per part id: the world transform applied to the part's mesh (assembly frame, as loaded) while it waits.
  std::map<std::string, Eigen::Isometry3d> part_poses;
  TriMesh fixture;  ///< world frame; may be empty (the parts then wait on the table)
};

/// Settings of the motion stage; lengths in metres, angles in radians, times in seconds.
struct MotionOptions {
  std::uint64_t seed = 0;             ///< every query's seed derives from it
  double query_time_s = 10.0;         ///< budget of one RRT-Connect query; past it the job fails naming the task
  double check_step_rad = 0.01;       ///< joint-space distance between the states checked along a motion
  double rrt_range_rad = 0.0;         ///< RRT-Connect extension length (0: OMPL's default, 20 % of the extent)
  double cartesian_step_m = 0.005;    ///< spacing of the IK waypoints along straight Cartesian segments
  double clear_step_m = 0.01;         ///< walks away from contact are tested for clearance this often
  double clear_max_m = 0.15;          ///< longest walk per direction before giving up on buffered clearance
  double lift_contact_m = 0.01;       ///< a picked part may touch what it rests on for this much of its lift
  double insert_speed_m_s = 0.003;    ///< speed of the part along the insertion (the paper's 0.3 cm/s)
  double cartesian_speed_m_s = 0.05;  ///< speed cap of the other Cartesian segments (lifts, approaches, retracts)
  double gripper_speed_m_s = 0.05;    ///< change of the finger gap per second
  double max_joint_jump_rad = 0.25;   ///< largest joint change between consecutive Cartesian IK waypoints
  /// The standing arm's gripper is tested against the moving arm's part this much more open (opening ratio; 0.4 mm
  /// per Panda finger): closed on its part, its pads lie on that part's faces, and a part flush with those faces
  /// (the bracket's angle on its plate) meets them at zero depth without entering them.
  double closed_slack_ratio = 0.01;
  /// Acceleration limits per joint, rad/s²; empty: the Franka datasheet values for a 7-joint Panda, else 5 rad/s².
  Eigen::VectorXd acceleration_limits;
  /// Fraction of the URDF velocity limits used: a time-optimal profile rides its limits, and the 5 % left is the
  /// margin a tracking controller needs to stay within them (the verify stage measures the tracked motion).
  double velocity_scale = 0.95;
  double acceleration_scale = 1.0;  ///< fraction of the acceleration limits used
  TimingOptions timing;
};

/// What a task does.
enum class TaskKind {
  Transit,   ///< an arm without a part: to a pickup or back to rest (free motion, then the final approach)
  Transfer,  ///< an arm carrying a part: from the fixture to the pre-insertion pose, or the first part to the assembly
  Insert,    ///< the move arm pushes its part along the reversed disassembly path into the assembled pose
  Retract,   ///< an arm that has let go backs off along its approach axis
  Switch,    ///< the hold arm moves to a grasp on another assembled part
  Handover,  ///< the hold arm moves to a grasp on the part the move arm still holds
  Gripper,   ///< a gripper opens or closes (the arm stands still)
};
/// "transit", "transfer", "insert", "retract", "switch", "handover", "gripper".
const char* to_string(TaskKind kind);

/// A rigid transform as files store it: position (m) and unit quaternion (w, x, y, z). Kept in this form in the
/// result so that motion.json round-trips exactly.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  static Pose from(const Eigen::Isometry3d& t);
  Eigen::Isometry3d isometry() const;
};

/// A part rigidly held by an arm: its pose in that arm's gripper frame (the world transform of its assembly-frame
/// mesh is gripper pose · in_gripper), metres.
struct HeldPart {
  std::string part;
  Pose in_gripper;
};

/// One arm at the start of a task: joints (rad), gripper opening ratio, the part it holds.
struct ArmState {
  Eigen::VectorXd q;
  double opening = kOpenRatioRest;
  std::optional<HeldPart> held;
};

/// Where a part is during a task.
enum class PartPlace { Fixture, Assembled, Held };
/// "fixture", "assembled", "held".
const char* to_string(PartPlace place);

/// A part's place at the start of a task and its world pose then (the transform of its assembly-frame mesh). A held
/// part moves with the gripper of `arm` (the first arm that holds it; during a handover both arms do).
struct PartPlacement {
  std::string part;
  PartPlace place = PartPlace::Fixture;
  std::optional<ArmRole> arm;
  Pose pose;
};

/// A stretch of a task (task time, s) during which the held part may touch the listed bodies: part ids, "fixture"
/// or "table" (the insertion into the assembly; a part leaving what it rests on).
struct ContactWindow {
  double from_s = 0.0, to_s = 0.0;
  std::vector<std::string> with;
};

/// One command of the script: an arm motion (joint trajectory with the fields of ROS 2
/// trajectory_msgs/JointTrajectory: joint_names and per point positions, velocities, accelerations and
/// time_from_start = times) or a gripper command (opening from → to over the task's duration, no joint samples).
struct MotionTask {
  ArmRole arm = ArmRole::Move;
  TaskKind kind = TaskKind::Transit;
  std::string part;      ///< the part carried, grasped or released; empty when none
  int step = 0;          ///< sequence step (assembly order) the task belongs to
  double start_s = 0.0;  ///< start on the job's timeline (tasks run one after another), s
  double duration_s = 0.0;
  double trapezoid_duration_s = 0.0;            ///< the same path timed by the per-segment trapezoid baseline
  std::vector<std::string> joint_names;         ///< "<arm>_<URDF joint name>", e.g. "move_panda_joint1"
  TimedSamples trajectory;                      ///< empty for gripper tasks
  double opening_from = 0.0, opening_to = 0.0;  ///< gripper opening ratio at the start and the end
  double width_from_m = 0.0, width_to_m = 0.0;  ///< finger gap at the start and the end
  std::array<ArmState, 2> start;                ///< both arms at the task's start, indexed by ArmRole
  std::vector<PartPlacement> parts;             ///< every part, sorted by id
  std::vector<ContactWindow> contacts;          ///< where the held part may touch other bodies
  std::uint64_t seed = 0;                       ///< seed of the task's RRT-Connect query (0: none was run)
  bool buffered = true;  ///< the free motion kept the collision buffers (false: an end needed the unbuffered check)
};

/// A task that could not be planned: where in the script, which arm, from where to where, and why.
struct MotionFailure {
  int step = 0;
  ArmRole arm = ArmRole::Move;
  TaskKind kind = TaskKind::Transit;
  std::string part;
  Eigen::VectorXd start, goal;  ///< joint vectors, rad (goal empty when it was a pose IK did not reach)
  std::string reason;
};

/// Work done by the stage (deterministic: independent of the worker count and of the machine's speed).
struct MotionCounters {
  std::uint64_t queries = 0;          ///< RRT-Connect queries run
  std::uint64_t validity_checks = 0;  ///< configurations checked for collision
  std::uint64_t ik_calls = 0;
  std::uint64_t collision_queries = 0;  ///< narrow-phase FCL calls (after bounding-box culling)
};

/// Outcome of motion planning: Succeeded with the tasks in execution order, or Failed with `failure` naming the task.
struct MotionResult {
  Status status = Status::Succeeded;
  std::string message;
  std::string workcell;
  double sample_rate_hz = 100.0;
  std::vector<MotionTask> tasks;
  std::optional<MotionFailure> failure;
  MotionCounters counters;
  double duration_s = 0.0;            ///< the whole script, time-optimal
  double trapezoid_duration_s = 0.0;  ///< the whole script with the trapezoid baseline
  /// Wall time of every RRT-Connect query, s (for benchmarks; not in motion.json, it differs between runs).
  std::vector<double> query_seconds;
};

/// Plans the motions of the script from the earlier stages' results and the pickup scene. Output is identical for
/// any executor. Throws Cancelled when `cancel` fires, InputError when the inputs disagree (a part without a pickup
/// pose, unknown grasp ids, a sequence that is not succeeded).
MotionResult plan_motion(const Assembly& assembly, const PrecedenceResult& precedence, const GraspResult& grasps,
                         const SequenceResult& sequence, const Workcell& workcell, const PickupScene& pickup,
                         const MotionOptions& options, Executor& executor, const CancelToken& cancel,
                         ProgressSink& progress);

/// The `tandem.motion/1` document.
nlohmann::json motion_json(const MotionResult& result);

/// Reads a `tandem.motion/1` document back (the checkpoint of an interrupted job): motion_json of the result
/// reproduces the document exactly. Throws InputError when it is malformed or names parts not in `assembly`.
MotionResult motion_from_json(const nlohmann::json& document, const Assembly& assembly);

/// The summary of a `tandem.motion/1` document: "text" (one line: tasks, handovers, durations, queries, or the
/// failure) and, when it succeeded, `tasks`, `duration_s`, `trapezoid_duration_s`, `sample_rate_hz`.
nlohmann::json motion_summary(const nlohmann::json& document);

}  // namespace tandem::planner
