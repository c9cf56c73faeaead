#pragma once
#include <memory>
#include <vector>

#include "tandem/planner/assembly.h"
#include "tandem/planner/mesh.h"

namespace tandem::planner {

/// Inside/outside and distance queries on one closed mesh (CGAL AABB tree), built once, read-only afterwards.
class SolidQuery {
 public:
  explicit SolidQuery(const TriMesh& mesh);
  ~SolidQuery();
  SolidQuery(SolidQuery&&) noexcept;
  /// True when p lies strictly inside the closed mesh.
  bool inside(const Eigen::Vector3d& p) const;
  /// Unsigned distance from p to the surface, metres.
  double distance(const Eigen::Vector3d& p) const;
  /// Distance from p to the surface when p is inside and farther than `at_least` from it, else 0 (metres).
  double depth_if_inside(const Eigen::Vector3d& p, double at_least) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Depth (metres) by which the surface of solid `a` reaches into solid `b`, both in the same frame. Coplanar
/// touching gives 0. Used as the pair's initial-contact allowance and for the interpenetration check.
/// Method: FCL finds the triangles of `a` that intersect `b`'s surface; those are probed at their vertices and at
/// interior points at most `sample_spacing` apart (at most 16 per edge). Every other connected region of `a`'s
/// surface cannot cross `b`'s surface, so it lies wholly inside or outside `b`: one inside test per region decides,
/// and a region inside contributes its deepest vertex.
double penetration_depth(const TriMesh& a, const Bvh& a_bvh, const TriMesh& b, const Bvh& b_bvh,
                         const SolidQuery& b_solid, double sample_spacing);

/// Convex hull of a point set as a closed, outward-oriented triangle mesh.
TriMesh convex_hull(const std::vector<Eigen::Vector3d>& points);

}  // namespace tandem::planner
