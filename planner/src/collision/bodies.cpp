#include "tandem/planner/collision/bodies.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/detail/gjk_solver_libccd.h>
#include <fcl/narrowphase/detail/traversal/collision/mesh_shape_collision_traversal_node.h>
#include <fcl/narrowphase/detail/traversal/collision_node.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace tandem::planner::collision {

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
  for (const auto& n : b.normals) {
    double top = -std::numeric_limits<double>::infinity();
    for (const auto& v : mesh.vertices) top = std::max(top, n.dot(v));
    b.support.push_back(top);
  }
  auto convex = std::make_shared<fcl::Convexd>(verts, static_cast<int>(mesh.faces.size()), faces);
  convex->computeLocalAABB();
  b.shape = convex;
  return b;
}

TriMesh buffered_mesh(const TriMesh& mesh, double buffer) {
  std::vector<Eigen::Vector3d> n(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d fn =
        (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    if (!(fn.norm() > 0.0)) continue;
    // Angle-weighted: each face counts with its interior angle at the vertex (trimesh's vertex_normals, SPEC 1.5).
    // Unlike area weights this does not depend on how a planar facet is split into triangles, and it grows a box
    // corner by buffer/√3 per axis as the reference does, where area weights grew the hand box 0.8-0.9 cm a side.
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d a = mesh.vertices[f[(c + 1) % 3]] - mesh.vertices[f[c]];
      const Eigen::Vector3d b = mesh.vertices[f[(c + 2) % 3]] - mesh.vertices[f[c]];
      n[f[c]] += std::atan2(a.cross(b).norm(), a.dot(b)) * fn.normalized();
    }
  }
  TriMesh out = mesh;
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
    if (n.dot(corner) > p.body->support[i] + n.dot(t)) return false;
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

bool holds_vertex(const Placed& a, const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& offset) {
  constexpr double kDepth = 1e-7;  // clear of GJK's tolerance: such a vertex's triangles do intersect `a`
  const Eigen::Vector3d lo = a.box.min - offset, hi = a.box.max - offset;
  const Eigen::Matrix3d rt = a.pose.linear().transpose();
  const Eigen::Vector3d t = a.pose.translation() - offset;
  const auto& normals = a.body->normals;
  const auto& offsets = a.body->offsets;
  for (const auto& v : vertices) {
    if ((v.array() < lo.array()).any() || (v.array() > hi.array()).any()) continue;
    const Eigen::Vector3d local = rt * (v - t);
    bool inside = true;
    for (std::size_t i = 0; i < normals.size() && inside; ++i) inside = normals[i].dot(local) < offsets[i] - kDepth;
    if (inside) return true;
  }
  return false;
}

bool touches_part(const Placed& a, const Part& part, const Eigen::Vector3d& offset, const Aabb& part_box,
                  Tally& tally) {
  if (!a.box.overlaps(part_box)) return false;
  if (holds_vertex(a, part.mesh.vertices, offset)) return true;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = offset;
  return touches_mesh(a, *part.bvh, pose, part_box, tally);
}

namespace {

using Solver = fcl::detail::GJKSolver_libccd<double>;

// FCL's convex-vs-mesh traversal with a separating-plane test in front of each leaf's GJK call. A body near a finely
// tessellated part (gamepad's 52k-triangle joysticks) reaches thousands of leaves per query whose bounding boxes
// overlap it; nearly all lie beyond one of the body's face planes, or have the whole body beyond their own plane,
// which a few dot products show. Only triangles separated by more than kCull are skipped, well clear of GJK's 1e-6 m
// collision tolerance, so every answer is GJK's own.
class CulledNode : public fcl::detail::MeshShapeCollisionTraversalNodeOBBRSS<fcl::Convexd, Solver> {
 public:
  static constexpr double kCull = 1e-5;
  const ConvexBody* body = nullptr;
  Eigen::Matrix3d rotation;     // mesh frame -> body frame
  Eigen::Vector3d translation;  // mesh frame -> body frame

  void leafTesting(int b1, int b2) const override {
    const fcl::Triangle& tri = this->tri_indices[this->model1->getBV(b1).primitiveId()];
    const Eigen::Vector3d v0 = rotation * this->vertices[tri[0]] + translation;
    const Eigen::Vector3d v1 = rotation * this->vertices[tri[1]] + translation;
    const Eigen::Vector3d v2 = rotation * this->vertices[tri[2]] + translation;
    for (std::size_t i = 0; i < body->normals.size(); ++i) {
      const Eigen::Vector3d& n = body->normals[i];
      if (std::min({n.dot(v0), n.dot(v1), n.dot(v2)}) > body->support[i] + kCull) return;
    }
    const Eigen::Vector3d fn = (v1 - v0).cross(v2 - v0);
    const double len = fn.norm();
    if (len > 0.0) {
      const Eigen::Vector3d n = fn / len;
      const double d = n.dot(v0);
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto& p : body->vertices) {
        const double s = n.dot(p) - d;
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
      if (lo > kCull || hi < -kCull) return;
    }
    MeshShapeCollisionTraversalNodeOBBRSS::leafTesting(b1, b2);
  }
};

}  // namespace

bool touches_mesh(const Placed& a, const Bvh& mesh, const Eigen::Isometry3d& pose, const Aabb& mesh_box, Tally& tally) {
  if (!a.box.overlaps(mesh_box)) return false;
  ++tally.collision_queries;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  Solver solver;
  solver.collision_tolerance = request.gjk_tolerance;
  CulledNode node;
  fcl::detail::initialize(node, mesh, pose, *a.body->shape, a.pose, &solver, request, result);
  node.body = a.body;
  const Eigen::Isometry3d mesh_to_body = a.pose.inverse() * pose;
  node.rotation = mesh_to_body.linear();
  node.translation = mesh_to_body.translation();
  fcl::detail::collide(&node);
  return result.isCollision();
}

bool meshes_touch(const Bvh& a, const Eigen::Isometry3d& pose_a, const Aabb& box_a, const Bvh& b,
                  const Eigen::Isometry3d& pose_b, const Aabb& box_b, Tally& tally) {
  if (!box_a.overlaps(box_b)) return false;
  ++tally.collision_queries;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&a, pose_a, &b, pose_b, request, result);
  return result.isCollision();
}

Aabb transformed_box(const Aabb& local, const Eigen::Isometry3d& pose) {
  Aabb out;
  for (int c = 0; c < 8; ++c)
    out.extend(pose * Eigen::Vector3d(c & 1 ? local.max.x() : local.min.x(), c & 2 ? local.max.y() : local.min.y(),
                                      c & 4 ? local.max.z() : local.min.z()));
  return out;
}

bool any_below(const std::vector<Placed>& bodies, double z) {
  return std::any_of(bodies.begin(), bodies.end(), [&](const Placed& p) { return p.box.min.z() < z; });
}

bool any_touches_box(const std::vector<Placed>& bodies, const Aabb& box) {
  return std::any_of(bodies.begin(), bodies.end(), [&](const Placed& p) { return touches_box(p, box); });
}

bool leaves_workspace(const Aabb& box, const Aabb& workspace) {
  return (box.min.array() < workspace.min.array() - 0.001).any() || (box.max.array() > workspace.max.array()).any();
}

bool leaves_workspace(const std::vector<Placed>& bodies, const Aabb& workspace) {
  return std::any_of(bodies.begin(), bodies.end(), [&](const Placed& p) { return leaves_workspace(p.box, workspace); });
}

GripperBodies gripper_bodies(const Gripper& gripper, double ratio, const CollisionBuffers& buffers) {
  GripperBodies g;
  for (auto& piece : gripper.geometry(ratio)) {
    const double buffer = piece.kind == PieceKind::Finger ? buffers.finger : buffers.hand;
    g.plain.push_back(make_convex(piece.mesh));
    g.buffered.push_back(make_convex(buffered_mesh(piece.mesh, buffer)));
    g.kinds.push_back(piece.kind);
    g.meshes.push_back(std::move(piece.mesh));
  }
  return g;
}

std::vector<Placed> place_arm(const Arm& arm, const std::vector<ConvexBody>& bodies, const std::vector<int>& link,
                              const JointRef& q) {
  thread_local ChainPoses poses;
  arm.robot->forward(q, arm.base, poses);
  return place_arm(poses, bodies, link);
}

std::vector<Placed> place_arm(const ChainPoses& poses, const std::vector<ConvexBody>& bodies,
                              const std::vector<int>& link) {
  std::vector<Placed> out;
  out.reserve(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i)
    out.push_back(place(bodies[i], poses.links[link[i]], static_cast<int>(i)));
  return out;
}

std::vector<Placed> without_base(const ArmBodies& arm, std::vector<Placed> links) {
  links.erase(std::remove_if(links.begin(), links.end(), [&](const Placed& p) { return arm.joint[p.tag] < 0; }),
              links.end());
  return links;
}

namespace {

// A pair of `pairs` whose pieces touch, among the placed `links` (tagged with their piece index; missing ones are
// skipped). `bodies`, when given, stands in for the placed pieces' bodies at the same poses.
bool pairs_touch(const ArmBodies& arm, const std::vector<std::pair<int, int>>& pairs, const std::vector<Placed>& links,
                 const std::vector<ConvexBody>* bodies, Tally& tally) {
  if (pairs.empty()) return false;
  std::vector<const Placed*> by_piece(arm.plain.size(), nullptr);
  for (const auto& p : links) by_piece[p.tag] = &p;
  for (const auto& [i, j] : pairs) {
    if (!by_piece[i] || !by_piece[j]) continue;
    if (bodies ? touches(place((*bodies)[i], by_piece[i]->pose, i), place((*bodies)[j], by_piece[j]->pose, j), tally)
               : touches(*by_piece[i], *by_piece[j], tally))
      return true;
  }
  return false;
}

}  // namespace

bool self_collides(const ArmBodies& arm, const std::vector<Placed>& links, Tally& tally) {
  return pairs_touch(arm, arm.self_pairs, links, nullptr, tally);
}

bool self_collides_plain(const ArmBodies& arm, const std::vector<Placed>& links, Tally& tally) {
  return pairs_touch(arm, arm.self_pairs_plain, links, &arm.plain, tally);
}

bool arm_touches_gripper(const ArmBodies& arm, const std::vector<Placed>& links, const std::vector<Placed>& gripper,
                         const std::vector<PieceKind>& kinds, Tally& tally) {
  for (const auto& l : links) {
    if (!arm.gripper_check[l.tag]) continue;
    for (std::size_t k = 0; k < gripper.size(); ++k)
      if (kinds[k] != PieceKind::Sensor && touches(l, gripper[k], tally)) return true;
  }
  return false;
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
      a.buffered.push_back(make_convex(buffered_mesh(piece, buffers.arm)));
      a.link.push_back(static_cast<int>(l));
      a.joint.push_back(links[l].joint);
    }
  // Pairs already touching at rest are modelling overlaps of the hulls (ur5e's base/upper arm, wrist 1/3), not
  // collisions: the reference lists such pairs by hand, this finds them.
  Tally tally;
  const auto rest = place_arm(arm, a.buffered, a.link, arm.rest);
  const auto rest_plain = place_arm(arm, a.plain, a.link, arm.rest);
  for (std::size_t i = 0; i < rest.size(); ++i)
    for (std::size_t j = i + 1; j < rest.size(); ++j) {
      if (std::abs(a.joint[i] - a.joint[j]) <= 1) continue;
      if (!touches(rest[i], rest[j], tally))
        a.self_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
      else if (!touches(rest_plain[i], rest_plain[j], tally))
        a.self_pairs_plain.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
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

}  // namespace tandem::planner::collision
