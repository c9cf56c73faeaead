// Insertion tasks from a plan (docs/insertion.md §1): which plug, socket and path each insert task of motion.json
// stands for, the arm's task-space inertia there, and the path-centric frame.
#include <algorithm>
#include <cmath>

#include "tandem/planner/error.h"
#include "tandem/sim/arm_model.h"
#include "tandem/sim/insertion.h"
#include "tandem/sim/mass.h"
#include "tandem/sim/tracking.h"

namespace tandem::sim {

using planner::InputError;

const char* to_string(SocketMode mode) { return mode == SocketMode::Subassembly ? "subassembly" : "predecessor"; }

SocketMode parse_socket_mode(const std::string& name, const std::string& where) {
  if (name == "subassembly") return SocketMode::Subassembly;
  if (name == "predecessor") return SocketMode::Predecessor;
  throw InputError(where + ": unknown socket mode '" + name + "', expected subassembly or predecessor");
}

PathFrame PathFrame::make(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, double path_length) {
  const Eigen::Vector3d path = goal - start;
  const double length = path.norm();
  if (!(length > 1e-9) || !(path_length > 0))
    throw InputError("insertion path: start and goal coincide (" + std::to_string(length) + " m apart)");
  PathFrame f;
  f.start = start;
  f.goal = goal;
  // The smallest rotation taking the insertion direction onto −z; for +z (antiparallel) Eigen picks a half turn
  // about an axis perpendicular to both, where the reference's formula would leave the frame unrotated.
  f.rotation = Eigen::Quaterniond::FromTwoVectors(path / length, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  f.scale = length / path_length;
  return f;
}

Eigen::Vector3d PathFrame::to_frame(const Eigen::Vector3d& world) const {
  Eigen::Vector3d r = rotation * world;
  r.z() /= scale;
  return r;
}

Eigen::Vector3d PathFrame::to_world(const Eigen::Vector3d& frame) const {
  Eigen::Vector3d r = frame;
  r.z() *= scale;
  return rotation.transpose() * r;
}

Eigen::Vector3d PathFrame::target_delta(const Eigen::Vector3d& action, const Eigen::Vector3d& plug, double scale_m,
                                        bool open_loop) const {
  // The residual toward the planned goal, normalised in the scaled frame (so its world length reaches s along the
  // axis); a plug exactly at the goal has none.
  const Eigen::Vector3d r = goal - plug;
  const double scaled = to_frame(r).norm();
  const Eigen::Vector3d residual = scaled > 1e-12 ? Eigen::Vector3d(r / scaled) : Eigen::Vector3d::Zero();
  if (open_loop) return scale_m * residual;
  const Eigen::Vector3d a = action.cwiseMax(-1.0).cwiseMin(1.0);
  return scale_m * (to_world(a) + residual);
}

Eigen::Vector3d next_target(const TargetRule& rule, const PathFrame& frame, const Eigen::Vector3d& last,
                            const Eigen::Vector3d& fingertip, const Eigen::Vector3d& delta) {
  if (!rule.plai) return fingertip + delta;
  const Eigen::Vector3d lead = frame.rotation * (last + delta - fingertip);
  return fingertip + frame.rotation.transpose() * lead.cwiseMax(-rule.plai_clip).cwiseMin(rule.plai_clip);
}

namespace {

// The plug's direct predecessor in most contact with it (most contact points on the edge), ties by id; empty when
// it has none.
std::string predecessor(const planner::PrecedenceResult& precedence, const std::string& plug,
                        const std::vector<std::string>& placed) {
  std::string best;
  std::size_t best_points = 0;
  for (const auto& e : precedence.edges) {
    if (e.after != plug || std::find(placed.begin(), placed.end(), e.before) == placed.end()) continue;
    if (best.empty() || e.contact_points.size() > best_points) best = e.before, best_points = e.contact_points.size();
  }
  return best;
}

}  // namespace

std::vector<InsertionTask> insertion_tasks(const planner::Assembly& assembly, const planner::PrecedenceResult& precedence,
                                           const planner::MotionResult& motion, const planner::Workcell& workcell,
                                           SocketMode mode, const InsertionSettings& settings) {
  if (motion.status != planner::Status::Succeeded)
    throw InputError("insertion: the motion stage did not succeed (" + motion.message + "): no insertions to simulate");
  const planner::Arm& arm = workcell.move();
  std::vector<InsertionTask> out;
  for (std::size_t i = 0; i < motion.tasks.size(); ++i) {
    const planner::MotionTask& t = motion.tasks[i];
    if (t.kind != planner::TaskKind::Insert) continue;
    const std::string where = "insertion: motion task " + std::to_string(i) + " (insert of part '" + t.part + "')";
    const planner::ArmState& start = t.start[static_cast<int>(planner::ArmRole::Move)];
    if (!start.held || start.held->part != t.part) throw InputError(where + ": the move arm does not hold the part");
    const planner::Part* plug = assembly.find(t.part);
    if (!plug) throw InputError(where + ": the part is not in the assembly");
    if (t.trajectory.positions.size() < 2) throw InputError(where + ": fewer than two samples");

    InsertionTask task;
    task.step = t.step;
    task.motion_task = i;
    task.plug = t.part;
    task.mode = mode;
    task.opening = start.opening;
    task.table_z = workcell.table_z;
    const Eigen::Isometry3d in_gripper = start.held->in_gripper.isometry();
    task.plug_start = arm.gripper_pose_at(t.trajectory.positions.front()) * in_gripper;
    std::vector<std::string> placed;
    bool have_pose = false;
    for (const planner::PartPlacement& p : t.parts) {
      if (p.part == t.part || p.place == planner::PartPlace::Fixture) continue;
      placed.push_back(p.part);
      if (!have_pose) task.socket_pose = p.pose.isometry(), have_pose = true;
    }
    if (placed.empty()) throw InputError(where + ": nothing is placed to insert it into");
    task.plug_goal = task.socket_pose;  // every placed part, and the plug once inserted, sits at the assembled pose
    if (mode == SocketMode::Predecessor) {
      const std::string pred = predecessor(precedence, t.part, placed);
      // A plug without a placed predecessor (an extra precedence pair, say) meets the whole sub-assembly.
      task.socket = pred.empty() ? placed : std::vector<std::string>{pred};
    } else {
      task.socket = placed;
    }
    std::sort(task.socket.begin(), task.socket.end());

    // The impedance acts about the grasp centre (the reference's fingertip-centred frame); the tracked point is the
    // plug's centroid.
    const Eigen::Vector3d centre_gripper = arm.gripper.grasp_centre(task.opening);
    task.gripper_in_plug = in_gripper.inverse();
    task.fingertip = task.gripper_in_plug * centre_gripper;
    task.reference = solid_inertial(plug->mesh, settings.plug_density).com;
    task.frame = PathFrame::make(task.plug_start * task.reference, task.plug_goal * task.reference,
                                 settings.path_length);

    // Λ of the arm with its gripper and the plug, at the pre-insertion configuration.
    ArmModel model(arm.robot, arm.base,
                   task_loads(arm, HeldPart{t.part, in_gripper}, assembly, settings.plug_density));
    const Eigen::Vector3d point_flange = arm.gripper_pose(Eigen::Isometry3d::Identity()) * centre_gripper;
    try {
      task.inertia = model.task_space_inertia(t.trajectory.positions.front(), point_flange, settings.armature);
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
    out.push_back(std::move(task));
  }
  if (out.empty()) throw InputError("insertion: motion.json has no insert task");
  return out;
}

}  // namespace tandem::sim
