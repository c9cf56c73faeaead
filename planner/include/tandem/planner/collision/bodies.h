#pragma once
// Collision bodies of the grasp and motion stages: convex robot/gripper pieces (FCL convex, GJK) placed in the world,
// tested against part BVHs, against each other and against the axis-aligned obstacles of the workcell.
#include <fcl/geometry/shape/convex.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/mesh.h"
#include "tandem/planner/robot/gripper.h"
#include "tandem/planner/robot/workcell.h"

namespace tandem::planner::collision {

/// A convex piece in its own frame (metres): FCL shape, vertices for bounding boxes, face planes for box tests.
struct ConvexBody {
  std::shared_ptr<const fcl::Convexd> shape;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3d> normals;  ///< unit outward face normals
  std::vector<double> offsets;           ///< normals[i]·x ≤ offsets[i] inside
  /// max over vertices of normals[i]·v: the planes that bound the vertices' hull, which FCL's GJK collides. They
  /// differ from `offsets` where buffering left the piece slightly non-convex; separating tests use these.
  std::vector<double> support;
};
ConvexBody make_convex(const TriMesh& mesh);
/// Every vertex pushed `buffer` m along its angle-weighted vertex normal (SPEC 1.5, the reference's buffering: any
/// box grows by buffer/√3 per axis, however its faces are triangulated). A true offset (hull of face-offset vertices)
/// was tried: one CGAL hull per gripper piece and candidate took ¾ of the stage's time, and its larger margins left car
/// wheels 0 and 5 ungraspable. Also used on (non-convex) part and fixture meshes, as the reference buffers still parts
/// in motion planning.
TriMesh buffered_mesh(const TriMesh& mesh, double buffer);

/// A body at a world pose with its world bounding box (from the transformed vertices, so it is tight).
struct Placed {
  const ConvexBody* body = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Aabb box;
  int tag = 0;  ///< caller's label (link index, piece index)
};
Placed place(const ConvexBody& body, const Eigen::Isometry3d& pose, int tag = 0);

/// Work counters of one worker; summed by the caller in index order.
struct Tally {
  std::uint64_t collision_queries = 0;
  std::uint64_t ik_calls = 0;
  void add(const Tally& o) {
    collision_queries += o.collision_queries;
    ik_calls += o.ik_calls;
  }
};

/// Convex body vs axis-aligned box (solid): separating axes of the box and of the body's faces, each face's plane
/// moved out to the body's farthest vertex (`support`). Edge–edge axes are left out, so a body that misses a box
/// edge-on by a hair may count as touching it (conservative).
bool touches_box(const Placed& p, const Aabb& box);
/// Convex vs convex (boxes first, then GJK).
bool touches(const Placed& a, const Placed& b, Tally& tally);
/// Convex vs a part's surface (its BVH) translated by `offset`; `part_box` is the part's world box at that offset.
/// The BVH query's answer, found sooner when a part vertex lies inside `a` (a touch without the query). (A convex-hull
/// pre-test was measured and left out: FCL 0.7's GJK between a part's hull and a 101-vertex arm link missed
/// penetrations that fcl::distance reported, 30 times in gamepad's grasp stage.)
bool touches_part(const Placed& a, const Part& part, const Eigen::Vector3d& offset, const Aabb& part_box, Tally& tally);
/// True when some of `vertices`, translated by `offset`, lies inside `a` deeper than 1e-7 m.
bool holds_vertex(const Placed& a, const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& offset);
/// Convex vs a mesh BVH placed at the world pose `pose`; `mesh_box` is the mesh's world box there. FCL's traversal and
/// GJK, with leaves that a face plane of the body or the triangle's own plane separates skipped before GJK.
bool touches_mesh(const Placed& a, const Bvh& mesh, const Eigen::Isometry3d& pose, const Aabb& mesh_box, Tally& tally);
/// Mesh vs mesh, both placed in the world, boxes first. Surface BVHs: a mesh wholly inside the other does not touch.
bool meshes_touch(const Bvh& a, const Eigen::Isometry3d& pose_a, const Aabb& box_a, const Bvh& b,
                  const Eigen::Isometry3d& pose_b, const Aabb& box_b, Tally& tally);
/// World box of a local box moved by `pose` (its eight corners): a conservative box of the moved contents.
Aabb transformed_box(const Aabb& local, const Eigen::Isometry3d& pose);
/// True when any body's world box dips below height z (the table, a ground margin).
bool any_below(const std::vector<Placed>& bodies, double z);
bool any_touches_box(const std::vector<Placed>& bodies, const Aabb& box);
/// True when a world box leaves `workspace` (its lower corner lowered by 1 mm): the arm's workspace shell (SPEC 1.3)
/// as a containment test.
bool leaves_workspace(const Aabb& box, const Aabb& workspace);
/// True when any body's world box leaves the workspace.
bool leaves_workspace(const std::vector<Placed>& bodies, const Aabb& workspace);

/// The pieces of a gripper at one opening, unbuffered and buffered (finger 2.5 mm, the rest 1 cm), gripper frame.
struct GripperBodies {
  std::vector<ConvexBody> plain, buffered;
  std::vector<PieceKind> kinds;
  std::vector<TriMesh> meshes;  ///< the unbuffered pieces (finger pads for contact points)
};
GripperBodies gripper_bodies(const Gripper& gripper, double ratio, const CollisionBuffers& buffers);

/// Arm link pieces, unbuffered and buffered, with the link pairs worth testing.
struct ArmBodies {
  std::vector<ConvexBody> plain, buffered;
  std::vector<int> link;   ///< link index of each piece
  std::vector<int> joint;  ///< the link's joint index (−1: base link, ignored against obstacles)
  /// Piece pairs tested for self-collision: links not adjacent in the chain and apart at the rest configuration.
  std::vector<std::pair<int, int>> self_pairs;
  /// Pairs that touch at rest only as buffered pieces: the motion stage tests them unbuffered (a buffered test would
  /// reject the rest configuration itself).
  std::vector<std::pair<int, int>> self_pairs_plain;
  std::vector<char> gripper_check;  ///< per piece: tested against the gripper (not the EEF link, not at rest contact)
};
ArmBodies arm_bodies(const Arm& arm, const CollisionBuffers& buffers);
/// The pieces of `bodies` (buffered or not) placed at joint configuration q.
std::vector<Placed> place_arm(const Arm& arm, const std::vector<ConvexBody>& bodies, const std::vector<int>& link,
                              const JointRef& q);
/// The same from poses FK has already computed.
std::vector<Placed> place_arm(const ChainPoses& poses, const std::vector<ConvexBody>& bodies,
                              const std::vector<int>& link);
/// `links` without the pieces of the base link, which sits on the table inside the corner of the workspace wall and
/// is ignored against obstacles (SPEC 1.3).
std::vector<Placed> without_base(const ArmBodies& arm, std::vector<Placed> links);
/// Arm self-collision: a pair of ArmBodies::self_pairs that touches. `links` are placed pieces tagged with their
/// piece index (missing pieces are skipped).
bool self_collides(const ArmBodies& arm, const std::vector<Placed>& links, Tally& tally);
/// A pair of ArmBodies::self_pairs_plain that touches, the unbuffered pieces placed where `links` (buffered or not)
/// are.
bool self_collides_plain(const ArmBodies& arm, const std::vector<Placed>& links, Tally& tally);
/// An arm piece flagged in ArmBodies::gripper_check touching a gripper piece other than the F/T sensor.
bool arm_touches_gripper(const ArmBodies& arm, const std::vector<Placed>& links, const std::vector<Placed>& gripper,
                         const std::vector<PieceKind>& kinds, Tally& tally);
std::vector<Placed> place_all(const std::vector<ConvexBody>& bodies, const Eigen::Isometry3d& pose);
/// World box of a set of placed bodies.
Aabb union_box(const std::vector<Placed>& placed);

}  // namespace tandem::planner::collision
