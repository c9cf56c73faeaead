// The motion scene (SPEC 7.2). The checks run cheapest first: boxes against the table and the workspace, the arm's
// own pieces, the other arm (culled by one box), then the part and fixture meshes (culled by their boxes).
#include "scene.h"

#include <fcl/narrowphase/collision.h>

#include <algorithm>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry/solid.h"

namespace tandem::planner::motion {
namespace {

Aabb mesh_box(const TriMesh& m) {
  Aabb b;
  for (const auto& v : m.vertices) b.extend(v);
  return b;
}

SceneMesh scene_mesh(const TriMesh& mesh, std::shared_ptr<const Bvh> plain, double buffer, bool with_buffer) {
  SceneMesh s;
  s.plain = plain ? std::move(plain) : build_bvh(mesh);
  s.box = mesh_box(mesh);
  if (with_buffer) {
    const TriMesh grown = buffered_mesh(mesh, buffer);
    s.buffered = build_bvh(grown);
    s.buffered_box = mesh_box(grown);
  } else {
    s.buffered = s.plain;
    s.buffered_box = s.box;
  }
  s.hull = convex_hull(mesh.vertices).vertices;
  return s;
}

KinematicLimits arm_limits(const Arm& arm, const MotionOptions& o) {
  const RobotModel& robot = *arm.robot;
  KinematicLimits l;
  l.velocity.resize(robot.dof());
  for (int k = 0; k < robot.dof(); ++k) l.velocity[k] = robot.joints()[k].velocity * o.velocity_scale;
  if (o.acceleration_limits.size() > 0) {
    if (o.acceleration_limits.size() != robot.dof())
      throw InputError("motion options: " + std::to_string(o.acceleration_limits.size()) +
                       " acceleration limits for the " + std::to_string(robot.dof()) + " joints of " + robot.name());
    l.acceleration = o.acceleration_limits;
  } else if (robot.name() == "panda" && robot.dof() == 7) {
    l.acceleration = panda_acceleration_limits();
  } else {
    l.acceleration = Eigen::VectorXd::Constant(robot.dof(), 5.0);
  }
  l.acceleration *= o.acceleration_scale;
  for (int k = 0; k < robot.dof(); ++k)
    if (!(l.velocity[k] > 0) || !(l.acceleration[k] > 0))
      throw InputError("motion: joint '" + robot.joints()[k].name + "' of " + robot.name() +
                       " has no positive velocity or acceleration limit (URDF <limit velocity>, motion options)");
  return l;
}

}  // namespace

int World::index(const std::string& id) const {
  const auto it = std::lower_bound(ids.begin(), ids.end(), id);
  return it != ids.end() && *it == id ? static_cast<int>(it - ids.begin()) : -1;
}

World make_world(const Assembly& assembly, const Workcell& workcell, const PickupScene& pickup,
                 const MotionOptions& options, Executor& executor, bool with_buffers) {
  World w;
  w.workcell = &workcell;
  w.options = options;
  w.assembled.translation() = workcell.assembly_centre;
  for (const Part& p : assembly.parts) {
    w.ids.push_back(p.id);
    const auto it = pickup.part_poses.find(p.id);
    if (it == pickup.part_poses.end()) throw InputError("pickup scene: no pickup pose for part '" + p.id + "'");
    w.pickup.push_back(it->second);
  }
  for (const auto& [id, pose] : pickup.part_poses)
    if (!assembly.find(id)) throw InputError("pickup scene: part '" + id + "' is not in the assembly");
  w.parts.resize(assembly.parts.size());
  const double buffer = workcell.buffers.part;
  executor.parallel_for(assembly.parts.size() + 1, [&](std::size_t i) {
    if (i < assembly.parts.size()) {
      w.parts[i] = scene_mesh(assembly.parts[i].mesh, assembly.parts[i].bvh, buffer, with_buffers);
    } else if (!pickup.fixture.faces.empty()) {
      w.fixture = scene_mesh(pickup.fixture, nullptr, buffer, with_buffers);
    }
  });
  for (ArmRole role : {ArmRole::Move, ArmRole::Hold}) {
    w.arms[static_cast<int>(role)] = arm_bodies(workcell.arm(role), workcell.buffers);
    w.limits[static_cast<int>(role)] = arm_limits(workcell.arm(role), options);
  }
  w.ground = std::make_shared<const fcl::Boxd>(100.0, 100.0, 1.0);
  w.arm_ground = workcell.table_z + workcell.ground_safety;
  // A part resting on the table touches it with coplanar faces: that is not a collision.
  w.part_ground_plain = workcell.table_z - 1e-4;
  w.part_ground_buffered = workcell.table_z + workcell.buffers.ground;
  return w;
}

Checker::Checker(const World& world, const Frozen& frozen)
    : world_(world),
      frozen_(frozen),
      arm_(world.workcell->arm(frozen.arm)),
      bodies_(world.arms[static_cast<int>(frozen.arm)]) {
  const Workcell& wc = *world.workcell;
  gripper_ = gripper_bodies(arm_.gripper, frozen.opening, wc.buffers);
  const ArmRole other_role = other_arm(frozen.arm);
  const Arm& other = wc.arm(other_role);
  const ArmBodies& ob = world.arms[static_cast<int>(other_role)];
  other_gripper_ = gripper_bodies(other.gripper, frozen.other_opening, wc.buffers);
  const Eigen::Isometry3d other_grip = other.gripper_pose_at(frozen.other_q);
  auto place_other = [&](const GripperBodies& g, bool buffered) {
    std::vector<Placed> out = place_arm(other, buffered ? ob.buffered : ob.plain, ob.link, frozen.other_q);
    for (const auto& p : place_all(buffered ? g.buffered : g.plain, other_grip)) out.push_back(p);
    return out;
  };
  other_plain_ = place_other(other_gripper_, false);
  other_buffered_ = place_other(other_gripper_, true);
  // Against this arm's part the other gripper opens by closed_slack_ratio (see MotionOptions).
  const double slack_ratio =
      std::min(frozen.other_opening + world.options.closed_slack_ratio, other.gripper.max_ratio());
  other_gripper_vs_parts_ = gripper_bodies(other.gripper, slack_ratio, wc.buffers);
  other_vs_part_plain_ = place_other(other_gripper_vs_parts_, false);
  other_vs_part_buffered_ = place_other(other_gripper_vs_parts_, true);
  // One early-out box per buffering around both sets.
  auto box_of_both = [](const std::vector<Placed>& a, const std::vector<Placed>& b) {
    Aabb box = union_box(a);
    const Aabb other = union_box(b);
    box.extend(other.min);
    box.extend(other.max);
    return box;
  };
  other_plain_box_ = box_of_both(other_plain_, other_vs_part_plain_);
  other_buffered_box_ = box_of_both(other_buffered_, other_vs_part_buffered_);
  for (const auto& [part, pose] : frozen.still) {
    const SceneMesh& m = world.parts[part];
    still_.push_back({part, pose, transformed_box(m.box, pose), transformed_box(m.buffered_box, pose)});
  }
  if (world.fixture) {
    fixture_box_ = world.fixture->box;
    fixture_buffered_box_ = world.fixture->buffered_box;
  }
}

bool Checker::held_on_ground(const Eigen::Isometry3d& pose, const Aabb& box, double top) {
  if (box.min.z() >= top) return false;
  ++tally.collision_queries;
  Eigen::Isometry3d slab = Eigen::Isometry3d::Identity();
  slab.translation() = Eigen::Vector3d(0, 0, top - 0.5);
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(world_.parts[frozen_.held].plain.get(), pose, world_.ground.get(), slab, request, result);
  return result.isCollision();
}

Hit Checker::check(const JointRef& q, bool buffered, Allow allow) {
  ++checks;
  arm_.robot->forward(q, arm_.base, poses_);
  const std::vector<Placed> all_links = place_arm(poses_, buffered ? bodies_.buffered : bodies_.plain, bodies_.link);
  const std::vector<Placed> links = without_base(bodies_, all_links);
  if (any_below(links, world_.arm_ground)) return {"arm-table"};
  if (leaves_workspace(links, arm_.workspace)) return {"arm-workspace"};
  if (self_collides(bodies_, links, tally) || self_collides_plain(bodies_, links, tally)) return {"arm-self"};
  const Eigen::Isometry3d grip = arm_.gripper_pose(poses_.tip);
  const std::vector<Placed> grip_plain = place_all(gripper_.plain, grip);
  const std::vector<Placed> grip_buffered = buffered ? place_all(gripper_.buffered, grip) : grip_plain;
  if (any_below(grip_buffered, world_.arm_ground)) return {"gripper-table"};
  if (leaves_workspace(grip_buffered, arm_.workspace)) return {"gripper-workspace"};
  if (arm_touches_gripper(bodies_, links, grip_plain, gripper_.kinds, tally)) return {"arm-gripper"};

  const bool held = frozen_.held >= 0;
  const SceneMesh* held_mesh = held ? &world_.parts[frozen_.held] : nullptr;
  Eigen::Isometry3d held_pose = Eigen::Isometry3d::Identity();
  Aabb held_box;
  if (held) {
    held_pose = grip * frozen_.held_in_gripper;
    for (const auto& v : held_mesh->hull) held_box.extend(held_pose * v);
    const double top = buffered && !allow.held_ground ? world_.part_ground_buffered : world_.part_ground_plain;
    if (!allow.held_contacts && held_on_ground(held_pose, held_box, top)) return {"held-table"};
    if (leaves_workspace(held_box, arm_.workspace)) return {"held-workspace"};
    // The links after the last joint move rigidly with the part: the grasp stage checked them once.
    const int eef = arm_.robot->dof() - 1;
    for (const auto& l : links)
      if (bodies_.joint[l.tag] < eef && touches_mesh(l, *held_mesh->plain, held_pose, held_box, tally))
        return {"arm-held", -1, l.tag};
  }

  // The other arm, frozen: its arm and gripper against this arm, gripper and part.
  const std::vector<Placed>& other = buffered ? other_buffered_ : other_plain_;
  const Aabb& other_box = buffered ? other_buffered_box_ : other_plain_box_;
  auto against_other = [&](const Placed& p) {
    if (!p.box.overlaps(other_box)) return false;
    for (const auto& o : other)
      if (touches(p, o, tally)) return true;
    return false;
  };
  for (const auto& l : all_links)
    if (against_other(l)) return {"arm-other-arm", -1, l.tag};
  for (const auto& g : grip_buffered)
    if (against_other(g)) return {"gripper-other-arm", -1, g.tag};
  if (held && held_box.overlaps(other_box))
    for (const auto& o : buffered ? other_vs_part_buffered_ : other_vs_part_plain_)
      if (touches_mesh(o, *held_mesh->plain, held_pose, held_box, tally)) return {"held-other-arm"};

  // Still parts and the fixture: arm buffered vs buffered, gripper as it is vs buffered, held part vs buffered.
  auto against_mesh = [&](const Bvh& mesh, const Eigen::Isometry3d& pose, const Aabb& box, int part,
                          const char* arm_what, const char* grip_what, const char* held_what) -> Hit {
    for (const auto& l : links)
      if (touches_mesh(l, mesh, pose, box, tally)) return {arm_what, part, l.tag};
    for (const auto& g : grip_plain)
      if (touches_mesh(g, mesh, pose, box, tally)) return {grip_what, part, g.tag};
    if (held && !allow.held_contacts && meshes_touch(*held_mesh->plain, held_pose, held_box, mesh, pose, box, tally))
      return {held_what, part};
    return {};
  };
  for (const Still& s : still_) {
    const SceneMesh& m = world_.parts[s.part];
    if (Hit h = against_mesh(buffered ? *m.buffered : *m.plain, s.pose, buffered ? s.buffered_box : s.box, s.part,
                             "arm-part", "gripper-part", "held-part"))
      return h;
  }
  if (world_.fixture) {
    const SceneMesh& f = *world_.fixture;
    if (Hit h = against_mesh(buffered ? *f.buffered : *f.plain, Eigen::Isometry3d::Identity(),
                             buffered ? fixture_buffered_box_ : fixture_box_, -1, "arm-fixture", "gripper-fixture",
                             "held-fixture"))
      return h;
  }
  return {};
}

std::vector<std::string> Checker::held_contacts(const JointRef& q, const std::vector<std::string>& skip) {
  std::vector<std::string> out;
  if (frozen_.held < 0) return out;
  auto tested = [&](const std::string& body) { return std::find(skip.begin(), skip.end(), body) == skip.end(); };
  const SceneMesh& m = world_.parts[frozen_.held];
  const Eigen::Isometry3d pose = gripper_pose(q) * frozen_.held_in_gripper;
  Aabb box;
  for (const auto& v : m.hull) box.extend(pose * v);
  for (const Still& s : still_)
    if (tested(world_.ids[s.part]) &&
        meshes_touch(*m.plain, pose, box, *world_.parts[s.part].plain, s.pose, s.box, tally))
      out.push_back(world_.ids[s.part]);
  if (world_.fixture && tested("fixture") &&
      meshes_touch(*m.plain, pose, box, *world_.fixture->plain, Eigen::Isometry3d::Identity(), fixture_box_, tally))
    out.push_back("fixture");
  if (tested("table") && held_on_ground(pose, box, world_.part_ground_plain)) out.push_back("table");
  return out;
}

SceneContact Checker::bodies(const Hit& hit) const {
  if (!hit) return {};
  const std::string role = to_string(frozen_.arm), other_role = to_string(other_arm(frozen_.arm));
  const std::string what = hit.what;
  const std::size_t dash = what.find('-');
  const std::string mover = what.substr(0, dash), obstacle = what.substr(dash + 1);
  auto held_name = [&] { return "held part '" + world_.ids[frozen_.held] + "'"; };
  auto piece_kind = [&] {
    switch (gripper_.kinds[hit.piece]) {
      case PieceKind::Hand: return " hand";
      case PieceKind::Knuckle: return " knuckle";
      case PieceKind::Finger: return " finger";
      case PieceKind::Sensor: return " sensor";
    }
    return "";
  };
  SceneContact c;
  if (mover == "arm") {
    c.first = role + " arm";
    if (hit.piece >= 0) c.first += " link " + arm_.robot->links()[bodies_.link[hit.piece]].name;
  } else if (mover == "gripper") {
    c.first = role + " gripper";
    if (hit.piece >= 0) c.first += piece_kind();
  } else {
    c.first = held_name();
  }
  if (obstacle == "part") c.second = "part '" + world_.ids[hit.part] + "'";
  else if (obstacle == "other-arm") c.second = other_role + " arm or gripper";
  else if (obstacle == "self") c.second = role + " arm (itself)";
  else if (obstacle == "gripper") c.second = role + " gripper";
  else if (obstacle == "held") c.second = held_name();
  else if (obstacle == "workspace") c.second = "workspace boundary";
  else c.second = obstacle;  // "table", "fixture"
  return c;
}

std::string Checker::describe(const Hit& hit) const {
  if (!hit) return "";
  std::string s = hit.what;
  if (hit.part >= 0) s += " " + world_.ids[hit.part];
  return s;
}

}  // namespace tandem::planner::motion
