// Collision bodies against FCL itself: the culled convex-vs-mesh traversal must give FCL's answer on every query, and
// a box that FCL finds touching a buffered piece must never be declared apart by the separating-plane test.
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tandem/planner/collision/bodies.h"
#include "tandem/planner/robot/workcell.h"

using namespace tandem::planner;

namespace {

const double kPi = std::acos(-1.0);

// A torus (major radius R, minor radius r, metres) on a fine grid: non-convex and finely tessellated, like the
// scanned parts whose many near-miss triangles the culling is for.
TriMesh torus(double R, double r, int around, int tube) {
  TriMesh m;
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < tube; ++j) {
      const double u = 2 * kPi * i / around, v = 2 * kPi * j / tube;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                              r * std::sin(v));
    }
  auto id = [&](int i, int j) { return (i % around) * tube + (j % tube); };
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < tube; ++j) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Every buffered and plain piece of the built-in Panda's arm and hand (hand at three openings).
std::vector<collision::ConvexBody> panda_pieces() {
  const Workcell w = load_workcell("panda");
  const collision::ArmBodies arm = collision::arm_bodies(w.move(), w.buffers);
  std::vector<collision::ConvexBody> out = arm.plain;
  out.insert(out.end(), arm.buffered.begin(), arm.buffered.end());
  for (double ratio : {0.1, 0.5, 1.0}) {
    const collision::GripperBodies g = collision::gripper_bodies(w.move().gripper, ratio, w.buffers);
    out.insert(out.end(), g.plain.begin(), g.plain.end());
    out.insert(out.end(), g.buffered.begin(), g.buffered.end());
  }
  return out;
}

Eigen::Isometry3d random_pose(std::mt19937_64& rng, const Eigen::Vector3d& centre, double spread) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::Quaterniond q(unit(rng), unit(rng), unit(rng), unit(rng));
  if (q.norm() < 1e-3) q = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = centre + spread * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  return pose;
}

}  // namespace

TEST(Collision, CulledMeshQueryGivesFclsAnswerNearAFineNonConvexMesh) {
  const TriMesh ring = torus(0.08, 0.03, 240, 120);  // 57,600 triangles, about 2 mm wide
  const auto bvh = build_bvh(ring);
  const Aabb ring_box = compute_stats(ring).aabb;
  const auto pieces = panda_pieces();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(0, 2 * kPi), radial(-0.05, 0.05);
  int hits = 0, misses = 0;
  collision::Tally tally;
  for (int k = 0; k < 3000; ++k) {
    const auto& body = pieces[k % pieces.size()];
    // Centres on the tube's surface ± 5 cm: many queries reach triangles without touching any.
    const double u = angle(rng), v = angle(rng), d = 0.03 + radial(rng);
    const Eigen::Vector3d centre((0.08 + d * std::cos(v)) * std::cos(u), (0.08 + d * std::cos(v)) * std::sin(u),
                                 d * std::sin(v));
    const collision::Placed placed = collision::place(body, random_pose(rng, centre, 0.0));
    const bool ours = collision::touches_mesh(placed, *bvh, Eigen::Isometry3d::Identity(), ring_box, tally);
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(body.shape.get(), placed.pose, bvh.get(), Eigen::Isometry3d::Identity(), request, result);
    ASSERT_EQ(ours, result.isCollision()) << "query " << k;
    (ours ? hits : misses)++;
  }
  // Both answers occur often, so agreement is not the trivial one.
  EXPECT_GT(hits, 500);
  EXPECT_GT(misses, 500);
}

TEST(Collision, BoxTestNeverSeparatesABoxThatFclFindsTouching) {
  // Buffering moves each vertex along its own normal, which leaves hull pieces slightly non-convex: the plane of a
  // buffered face can cut through the piece. Only planes that bound every vertex may separate.
  const auto pieces = panda_pieces();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int touching = 0;
  for (int k = 0; k < 20000; ++k) {
    const auto& body = pieces[k % pieces.size()];
    const collision::Placed placed = collision::place(body, random_pose(rng, Eigen::Vector3d::Zero(), 0.0));
    const Eigen::Vector3d size = placed.box.extent().cwiseMax(0.01);
    Aabb box;
    box.min = placed.box.min + Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).cwiseProduct(size) - 0.5 * size;
    box.max = box.min + 0.5 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).cwiseProduct(size);
    const fcl::Boxd shape(box.extent());
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = 0.5 * (box.min + box.max);
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(body.shape.get(), placed.pose, &shape, at, request, result);
    if (!result.isCollision()) continue;
    ++touching;
    ASSERT_TRUE(collision::touches_box(placed, box)) << "piece " << k % pieces.size() << ", query " << k;
  }
  EXPECT_GT(touching, 2000);
}
