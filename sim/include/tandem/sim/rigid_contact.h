#pragma once
// One rigid body in contact with static distance fields and a ground half-space: the physics of the insertion
// environment (docs/insertion.md). Points sampled on the body's surface are tested against the fields of the static
// shapes; each substep applies the external wrench, collects the contacts a substep can reach (speculative contacts,
// so nothing tunnels), and solves non-penetration and Coulomb friction on the velocities with projected
// Gauss–Seidel, then integrates (semi-implicit Euler). Deterministic: the same inputs give the same bits.
#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "tandem/planner/geometry/mesh.h"
#include "tandem/sim/sdf.h"

namespace tandem::sim {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Points on the surface of a rigid body (body frame, metres), ordered so that each cluster is a contiguous run of
/// points and each group a contiguous run of clusters; clusters and groups are culled as bounding spheres.
struct SurfacePoints {
  /// A bounding sphere (centre, radius; body frame, m) and the run [begin, end) it bounds: of points for a
  /// cluster, of clusters for a group.
  struct Sphere {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double radius = 0.0;
    int begin = 0, end = 0;
  };
  using Cluster = Sphere;
  std::vector<Eigen::Vector3d> points;
  std::vector<Sphere> clusters, groups;
  /// Per cluster whose points lie in one plane: the indices of its convex hull's vertices in that plane,
  /// hull[hull_begin[k] .. hull_begin[k + 1]); against a surface that is one plane there the distance is affine, its
  /// least value and every extreme lie at those vertices, so they alone are tested. Empty for a cluster that is not
  /// planar.
  std::vector<int> hull, hull_begin;
  planner::Aabb box;        ///< of the points, body frame
  double max_radius = 0.0;  ///< largest distance of a point from the body origin, m
};

/// How a surface is sampled; metres, radians.
struct SurfaceSampling {
  double spacing = 1e-3;       ///< largest distance between neighbouring points on a face
  double edge_spacing = 2.5e-4;  ///< spacing along sharp edges
  double sharp_angle = 0.35;   ///< an edge whose faces turn by more (about 20°) is sharp
};

/// Samples a closed mesh's surface: sharp edges every edge_spacing, faces about every spacing (one point per cell
/// of a grid of spacing/√2 that the surface crosses), mapped into the body frame by `to_body`. Deterministic.
std::vector<Eigen::Vector3d> sample_surface(const planner::TriMesh& mesh, const SurfaceSampling& sampling,
                                            const Eigen::Isometry3d& to_body = Eigen::Isometry3d::Identity());

/// Orders points into clusters of at most `cluster_size` points and groups of at most `group_size` clusters (median
/// splits along the longest axis).
SurfacePoints cluster_points(std::vector<Eigen::Vector3d> points, int cluster_size = 32, int group_size = 16);

/// A rigid body as the solver sees it: its surface points and its 6×6 spatial inertia about the body origin in
/// world axes, [linear; angular] (kg, kg·m, kg·m²); `mass` and `com` (body frame, m) give gravity its wrench.
struct RigidBody {
  SurfacePoints surface;
  Matrix6d inertia = Matrix6d::Identity();
  Matrix6d inverse_inertia = Matrix6d::Identity();  ///< inertia⁻¹ (make_body computes it)
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
};

/// A body from its points and spatial inertia (symmetric positive definite; throws InputError otherwise).
RigidBody make_body(SurfacePoints surface, const Matrix6d& inertia, double mass = 0.0,
                    const Eigen::Vector3d& com = Eigen::Vector3d::Zero());

/// The spatial inertia about the body origin (world axes = body axes at rest) of a body of `mass` kg with its centre
/// of mass at `com` (body frame, m) and rotational inertia `inertia_com` about it (kg·m²).
Matrix6d spatial_inertia(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia_com);

/// A static obstacle: a distance field placed at a world pose (world ← field frame); `tag` names it in contacts.
struct StaticShape {
  const SignedDistanceField* field = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  int tag = 0;
};

/// Settings of the contact solver; SI units.
struct ContactSettings {
  double friction = 0.75;           ///< Coulomb coefficient, body against every shape and the ground
  double dt = 1.0 / 120.0;          ///< substep, s
  int iterations = 12;              ///< most Gauss–Seidel sweeps per substep
  double tolerance = 1e-7;          ///< sweeps stop once no impulse changes by more, N·s
  double slop = 2e-5;               ///< contacts are collected this much beyond the reach of a substep, m
  double baumgarte = 0.3;           ///< fraction of a penetration removed per substep
  double max_depenetration = 0.05;  ///< fastest push out of a penetration, m/s
  double max_linear_speed = 1.0;    ///< speed caps of the body origin (the reference's per-link caps), m/s
  double max_angular_speed = 2 * M_PI;  ///< rad/s
  bool ground = true;               ///< the half-space z ≥ ground_z is an obstacle
  double ground_z = 0.0;            ///< world, m
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s², world
  int max_contacts = 24;            ///< contacts past this many are reduced per normal direction
  /// Contacts are collected this much beyond a substep's reach and reused (their distances moved with the body)
  /// while the body's motion since stays within it: a body at rest is not re-detected every substep, m.
  double reuse_margin = 1e-4;
};

/// The moving state of a body: pose (world ← body: p_world = rotation·p + position) and the velocity of the body
/// origin and the angular velocity, world frame, m/s and rad/s.
struct BodyState {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
};

/// A contact the solver used: world point and normal (out of the obstacle), signed distance (m, negative when
/// penetrating), the normal impulse it applied (N·s) and the obstacle (StaticShape::tag, or -1 for the ground).
struct Contact {
  Eigen::Vector3d point, normal;
  double distance = 0.0;
  double impulse = 0.0;
  int tag = 0;
  int point_index = 0;
  bool exact = true;  ///< the distance is exact (the fine band, or the ground), not a lower bound
};

/// Scratch kept between substeps of one body against one shape list (cluster culling state); not shared.
class ContactWorkspace {
 public:
  /// Forgets everything (a reset body, another shape list).
  void reset();
  /// The contacts of the last substep.
  const std::vector<Contact>& contacts() const { return contacts_; }
  /// Surface points tested against a field in the last substep (the cost of a substep).
  std::size_t points_tested() const { return points_tested_; }
  /// Everything it keeps between substeps (culling bounds, contacts, warm-start impulses), and back: a run restored
  /// from it continues bit for bit (a training checkpoint taken mid-episode). from_json throws InputError.
  nlohmann::json to_json() const;
  void from_json(const nlohmann::json& state);

 private:
  friend void step_body(const RigidBody&, BodyState&, const Vector6d&, const std::vector<StaticShape>&,
                        const ContactSettings&, ContactWorkspace&);
  // How far the points of a sphere (cluster or group) can reach in a substep: lin + ang · (|centre| + radius), m.
  struct Reach {
    double lin, ang;
    double operator()(const SurfacePoints::Sphere& s) const { return lin + ang * (s.centre.norm() + s.radius); }
  };
  // Collects the contacts of every body point within reach of a shape or the ground into contacts_, reduced.
  void detect(const SurfacePoints& surface, const Eigen::Matrix3d& rot, const Eigen::Vector3d& pos, const Reach& reach,
              const std::vector<StaticShape>& shapes, const ContactSettings& settings);
  double travel_ = 0.0;              // bound on how far any body point has moved since reset, m
  double detected_travel_ = -1.0;    // travel_ at the last detection (−1: none yet)
  double detected_reach_ = 0.0;      // the smallest reach contacts were collected within then (at the origin)
  std::vector<double> detected_distance_;     // per contact: its distance then
  std::vector<Eigen::Vector3d> detected_point_;  // per contact: its world point then
  std::vector<double> lambda_;                   // per contact: normal and two friction impulses, warm start
  // Per (shape, cluster) and (shape, group): the travel up to which it cannot touch that shape.
  std::vector<double> clear_until_, group_clear_until_;
  std::vector<Contact> contacts_, previous_;
  std::size_t points_tested_ = 0;
};

/// Advances the body one substep: `wrench` ([force; moment about the body origin], world, N and N·m) and gravity
/// act for settings.dt, contacts with `shapes` and the ground are resolved, then the pose is integrated.
void step_body(const RigidBody& body, BodyState& state, const Vector6d& wrench, const std::vector<StaticShape>& shapes,
               const ContactSettings& settings, ContactWorkspace& workspace);

}  // namespace tandem::sim
