#include "bodies.h"

#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <cmath>


namespace tandem::planner::grasps {

ConvexBody make_convex(const TriMesh& mesh) {
  ConvexBody b;
  b.vertices = mesh.vertices;
  auto verts = std::make_shared<std::vector<Eigen::Vector3d>>(mesh.vertices);
  auto faces = std::make_shared<std::vector<int>>();
  faces->reserve(mesh.faces.size() * 4);
  for (const auto& f : mesh.faces) {
    faces->insert(faces->end(), {3, f[0], f[1], f[2]});
    const Eigen::Vector3d n =
        (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    if (n.norm() < 1e-15) continue;
    b.normals.push_back(n.normalized());
    b.offsets.push_back(b.normals.back().dot(mesh.vertices[f[0]]));
  }
  auto convex = std::make_shared<fcl::Convexd>(verts, static_cast<int>(mesh.faces.size()), faces);
  convex->computeLocalAABB();
  b.shape = convex;
  return b;
}

TriMesh buffered_convex(const TriMesh& convex, double buffer) {
  std::vector<Eigen::Vector3d> n(convex.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& f : convex.faces) {
    const Eigen::Vector3d fn =
        (convex.vertices[f[1]] - convex.vertices[f[0]]).cross(convex.vertices[f[2]] - convex.vertices[f[0]]);
    for (int k : f) n[k] += fn;  // area-weighted
  }
  TriMesh out = convex;
  for (std::size_t i = 0; i < n.size(); ++i)
    if (n[i].norm() > 0) out.vertices[i] += buffer * n[i].normalized();
  return out;
}

Placed place(const ConvexBody& body, const Eigen::Isometry3d& pose, int tag) {
  Placed p;
  p.body = &body;
  p.pose = pose;
  p.tag = tag;
  for (const auto& v : body.vertices) p.box.extend(pose * v);
  return p;
}

bool touches_box(const Placed& p, const Aabb& box) {
  if (!p.box.overlaps(box)) return false;
  const Eigen::Matrix3d& r = p.pose.linear();
  const Eigen::Vector3d t = p.pose.translation();
  for (std::size_t i = 0; i < p.body->normals.size(); ++i) {
    const Eigen::Vector3d n = r * p.body->normals[i];
    // Lowest projection of the box onto n: its corner most against n.
    const Eigen::Vector3d corner((n.x() > 0 ? box.min.x() : box.max.x()), (n.y() > 0 ? box.min.y() : box.max.y()),
                                 (n.z() > 0 ? box.min.z() : box.max.z()));
    if (n.dot(corner) > p.body->offsets[i] + n.dot(t)) return false;
  }
  return true;
}

bool touches(const Placed& a, const Placed& b, Tally& tally) {
  if (!a.box.overlaps(b.box)) return false;
  ++tally.collision_queries;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(a.body->shape.get(), a.pose, b.body->shape.get(), b.pose, request, result);
  return result.isCollision();
}

bool touches_part(const Placed& a, const Bvh& part, const Eigen::Vector3d& offset, const Aabb& part_box,
                  Tally& tally) {
  if (!a.box.overlaps(part_box)) return false;
  ++tally.collision_queries;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = offset;
  fcl::collide(a.body->shape.get(), a.pose, &part, pose, request, result);
  return result.isCollision();
}

GripperBodies gripper_bodies(const Gripper& gripper, double ratio, const CollisionBuffers& buffers) {
  GripperBodies g;
  for (auto& piece : gripper.geometry(ratio)) {
    const double buffer = piece.kind == PieceKind::Finger ? buffers.finger : buffers.hand;
    g.plain.push_back(make_convex(piece.mesh));
    g.buffered.push_back(make_convex(buffered_convex(piece.mesh, buffer)));
    g.kinds.push_back(piece.kind);
    g.meshes.push_back(std::move(piece.mesh));
  }
  return g;
}

std::vector<Placed> place_arm(const Arm& arm, const std::vector<ConvexBody>& bodies, const std::vector<int>& link,
                              const JointRef& q) {
  thread_local ChainPoses poses;
  arm.robot->forward(q, arm.base, poses);
  std::vector<Placed> out;
  out.reserve(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i)
    out.push_back(place(bodies[i], poses.links[link[i]], static_cast<int>(i)));
  return out;
}

std::vector<Placed> place_all(const std::vector<ConvexBody>& bodies, const Eigen::Isometry3d& pose) {
  std::vector<Placed> out;
  out.reserve(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) out.push_back(place(bodies[i], pose, static_cast<int>(i)));
  return out;
}

Aabb union_box(const std::vector<Placed>& placed) {
  Aabb box;
  for (const auto& p : placed) {
    box.extend(p.box.min);
    box.extend(p.box.max);
  }
  return box;
}

ArmBodies arm_bodies(const Arm& arm, const CollisionBuffers& buffers) {
  ArmBodies a;
  const auto& links = arm.robot->links();
  for (std::size_t l = 0; l < links.size(); ++l)
    for (const auto& piece : links[l].convex) {
      a.plain.push_back(make_convex(piece));
      a.buffered.push_back(make_convex(buffered_convex(piece, buffers.arm)));
      a.link.push_back(static_cast<int>(l));
      a.joint.push_back(links[l].joint);
    }
  // Pairs already touching at rest are modelling overlaps of the hulls (ur5e's base/upper arm, wrist 1/3), not
  // collisions: the reference lists such pairs by hand, this finds them.
  Tally tally;
  const auto rest = place_arm(arm, a.buffered, a.link, arm.rest);
  for (std::size_t i = 0; i < rest.size(); ++i)
    for (std::size_t j = i + 1; j < rest.size(); ++j)
      if (std::abs(a.joint[i] - a.joint[j]) > 1 && !touches(rest[i], rest[j], tally))
        a.self_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  const GripperBodies g = gripper_bodies(arm.gripper, kOpenRatioRest, buffers);
  const auto grip = place_all(g.plain, arm.gripper_pose_at(arm.rest));
  const int eef_joint = arm.robot->dof() - 1;
  a.gripper_check.assign(rest.size(), 0);
  for (std::size_t i = 0; i < rest.size(); ++i) {
    if (a.joint[i] >= eef_joint || a.joint[i] < 0) continue;
    bool at_rest = false;
    for (std::size_t k = 0; k < grip.size(); ++k)
      if (g.kinds[k] != PieceKind::Sensor && touches(rest[i], grip[k], tally)) at_rest = true;
    a.gripper_check[i] = !at_rest;
  }
  return a;
}

}  // namespace tandem::planner::grasps
