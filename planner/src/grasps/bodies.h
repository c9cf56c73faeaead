#pragma once
// Collision bodies of the grasp stage: convex robot/gripper pieces (FCL convex, GJK) placed in the world, tested
// against part BVHs, against each other and against the axis-aligned obstacles of the workcell.
#include <fcl/geometry/shape/convex.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "tandem/planner/assembly.h"
#include "tandem/planner/gripper.h"
#include "tandem/planner/mesh.h"
#include "tandem/planner/workcell.h"

namespace tandem::planner::grasps {

/// A convex piece in its own frame (metres): FCL shape, vertices for bounding boxes, face planes for box tests.
struct ConvexBody {
  std::shared_ptr<const fcl::Convexd> shape;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3d> normals;  ///< unit outward face normals
  std::vector<double> offsets;           ///< normals[i]·x ≤ offsets[i] inside
};
ConvexBody make_convex(const TriMesh& mesh);
/// Every vertex pushed `buffer` m along its area-weighted vertex normal (SPEC 1.5, the reference's buffering: a box
/// grows by buffer/√3 per axis). A true offset (hull of face-offset vertices) was tried: one CGAL hull per gripper
/// piece and candidate took ¾ of the stage's time, and its larger margins left car wheels 0 and 5 ungraspable.
TriMesh buffered_convex(const TriMesh& convex, double buffer);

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

/// Convex body vs axis-aligned box (solid): separating axes of the box and of the body's faces. Edge–edge axes are
/// left out, so a body that misses a box edge-on by a hair may count as touching it (conservative).
bool touches_box(const Placed& p, const Aabb& box);
/// Convex vs convex (boxes first, then GJK).
bool touches(const Placed& a, const Placed& b, Tally& tally);
/// Convex vs a part's surface BVH translated by `offset`; `part_box` is the part's world box at that offset.
bool touches_part(const Placed& a, const Bvh& part, const Eigen::Vector3d& offset, const Aabb& part_box,
                  Tally& tally);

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
  std::vector<char> gripper_check;  ///< per piece: tested against the gripper (not the EEF link, not at rest contact)
};
ArmBodies arm_bodies(const Arm& arm, const CollisionBuffers& buffers);
/// The pieces of `bodies` (buffered or not) placed at joint configuration q.
std::vector<Placed> place_arm(const Arm& arm, const std::vector<ConvexBody>& bodies, const std::vector<int>& link,
                              const JointRef& q);
std::vector<Placed> place_all(const std::vector<ConvexBody>& bodies, const Eigen::Isometry3d& pose);
/// World box of a set of placed bodies.
Aabb union_box(const std::vector<Placed>& placed);

}  // namespace tandem::planner::grasps
