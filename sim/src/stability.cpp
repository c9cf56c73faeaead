#include "tandem/sim/stability.h"

#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "distance_field.h"
#include "simbody_arm.h"
#include "tandem/planner/error.h"
#include "tandem/planner/format.h"
#include "tandem/planner/random.h"

namespace tandem::sim {
namespace {

using detail::from_simtk;
using detail::to_simtk;
using planner::InputError;

// Splits every edge longer than `max_edge` at its midpoint until none is, keeping the mesh closed (an edge is split
// for both its faces) and its orientation. The elastic foundation puts one spring at each face centre, so a large
// face drawn as two triangles would rest on two springs and rock.
planner::TriMesh split_long_edges(planner::TriMesh m, double max_edge) {
  for (int pass = 0; pass < 32; ++pass) {
    std::map<std::pair<int, int>, int> mid;
    auto key = [](int a, int b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
    for (const auto& f : m.faces)
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        if ((m.vertices[a] - m.vertices[b]).norm() > max_edge && !mid.count(key(a, b))) {
          mid[key(a, b)] = static_cast<int>(m.vertices.size());
          m.vertices.push_back(0.5 * (m.vertices[a] + m.vertices[b]));
        }
      }
    if (mid.empty()) break;
    std::vector<std::array<int, 3>> faces;
    for (const auto& f : m.faces) {
      int split[3];
      int n = 0;
      for (int k = 0; k < 3; ++k) {
        const auto it = mid.find(key(f[k], f[(k + 1) % 3]));
        split[k] = it == mid.end() ? -1 : it->second;
        n += split[k] >= 0;
      }
      // Rotate so the split edges come first: edge k runs from v[k] to v[k+1].
      int r = 0;
      if (n == 1) r = split[0] >= 0 ? 0 : split[1] >= 0 ? 1 : 2;
      if (n == 2) r = split[2] < 0 ? 0 : split[0] < 0 ? 1 : 2;
      const int v0 = f[r], v1 = f[(r + 1) % 3], v2 = f[(r + 2) % 3];
      const int m0 = split[r], m1 = split[(r + 1) % 3], m2 = split[(r + 2) % 3];
      if (n == 0) faces.push_back(f);
      if (n == 1) faces.insert(faces.end(), {{v0, m0, v2}, {m0, v1, v2}});
      if (n == 2) faces.insert(faces.end(), {{m0, v1, m1}, {v0, m0, m1}, {v0, m1, v2}});
      if (n == 3) faces.insert(faces.end(), {{v0, m0, m2}, {m0, v1, m1}, {m2, m1, v2}, {m0, m1, m2}});
    }
    m.faces = std::move(faces);
  }
  return m;
}

// Angle-free area-weighted vertex normals, and a third of each adjacent face's area per vertex.
void vertex_normals(const planner::TriMesh& mesh, std::vector<Eigen::Vector3d>& normals, std::vector<double>& areas) {
  normals.assign(mesh.vertices.size(), Eigen::Vector3d::Zero());
  areas.assign(mesh.vertices.size(), 0.0);
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d c =
        (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    for (int k : f) {
      normals[static_cast<std::size_t>(k)] += c;
      areas[static_cast<std::size_t>(k)] += c.norm() / 6.0;
    }
  }
  for (auto& n : normals) n.normalize();
}

// Surface points for penalty contact, `spacing` apart on average (area-uniform, seeded by the part id so runs
// repeat), each standing for an equal share of the area, moved inward by `inset` along the face normal.
void sample_points(const std::string& id, const planner::TriMesh& mesh, const Eigen::Isometry3d& body_from_mesh,
                   double inset, double spacing, std::size_t max_points, std::vector<Eigen::Vector3d>& points,
                   std::vector<double>& areas) {
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& f : mesh.faces) {
    total += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
    cumulative.push_back(total);
  }
  const auto n =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::ceil(total / (spacing * spacing))), 64, max_points);
  planner::SplitMix rng(planner::stable_hash(id));
  points.clear();
  areas.assign(n, total / static_cast<double>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), rng.uniform() * total);
    const auto& f = mesh.faces[static_cast<std::size_t>(
        std::min<std::ptrdiff_t>(it - cumulative.begin(), static_cast<std::ptrdiff_t>(mesh.faces.size()) - 1))];
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]], &c = mesh.vertices[f[2]];
    const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
    points.push_back(body_from_mesh * (a + u * (b - a) + v * (c - a) - inset * normal));
  }
}

// The part's mesh as Simbody contact geometry, vertices in the body frame (centre of mass, world axes).
SimTK::ContactGeometry::TriangleMesh contact_mesh(const std::string& id, const planner::TriMesh& mesh,
                                                  const Eigen::Isometry3d& body_from_mesh, double inset) {
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> areas;
  vertex_normals(mesh, normals, areas);
  SimTK::Array_<SimTK::Vec3> vertices;
  SimTK::Array_<int> faces;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    vertices.push_back(to_simtk(Eigen::Vector3d(body_from_mesh * (mesh.vertices[i] - inset * normals[i]))));
  for (const auto& f : mesh.faces)
    for (int k : f) faces.push_back(k);
  try {
    return SimTK::ContactGeometry::TriangleMesh(vertices, faces);
  } catch (const std::exception& e) {
    throw InputError("part '" + id + "': its mesh cannot carry Simbody contact (" + e.what() + ")");
  }
}

}  // namespace

namespace {

// One part in the simulation: a free body, or part of Ground when held.
struct SimPart {
  std::size_t index;
  bool fixed;
  SimTK::MobilizedBody body;                           // Ground when fixed
  Eigen::Isometry3d start;                             // world pose of the body frame at t = 0
  Eigen::Isometry3d body_from_mesh;                    // the part's mesh frame in its body frame
  std::shared_ptr<const detail::DistanceField> field;  // mesh frame
  std::vector<Eigen::Vector3d> points;                 // body frame, moved inward by the inset (free parts only)
  std::vector<double> areas;                           // surface area each point stands for, m²
  planner::Aabb world_box;                             // at t = 0
};

// Penalty contact of every free part's surface points against the table plane and the other parts' distance fields:
// pressure k·depth + k·τ·(depth rate), equal and opposite on a free partner; friction from a tangential spring per
// touching point, anchored where the point first touched and dragged along only beyond the Coulomb limit μ·fn. A
// part held by friction therefore stays put: regularised (velocity-proportional) friction lets every tangentially
// loaded contact creep, so a wheel tilted in its shaft clearance kept turning (measured on car and beam).
class FieldContact : public SimTK::Force::Custom::Implementation {
 public:
  FieldContact(const std::vector<SimPart>& parts, double table_z, const StabilityOptions& o)
      : parts_(parts), table_z_(table_z), o_(o), pairs_(parts.size()), table_anchors_(parts.size()) {
    // Each free part's points that start within the contact margin of a partner's surface: only they can touch it
    // before the part has moved farther than a failing part moves (the run stops then).
    Eigen::Vector3d grad;
    for (std::size_t a = 0; a < parts_.size(); ++a) {
      if (parts_[a].fixed) continue;
      table_anchors_[a].resize(parts_[a].points.size());
      for (std::size_t b = 0; b < parts_.size(); ++b) {
        if (b == a || !parts_[a].world_box.overlaps(parts_[b].world_box, o_.contact_margin)) continue;
        // A held part's body is Ground: its mesh frame is body_from_mesh itself.
        const Eigen::Isometry3d b_body = parts_[b].fixed ? Eigen::Isometry3d::Identity() : parts_[b].start;
        const Eigen::Isometry3d to_field = (b_body * parts_[b].body_from_mesh).inverse() * parts_[a].start;
        Pair pair{b, {}, {}, {}};
        for (std::size_t i = 0; i < parts_[a].points.size(); ++i) {
          const double d = parts_[b].field->sample(to_field * parts_[a].points[i], grad);
          if (d >= o_.contact_margin) continue;
          pair.points.push_back(static_cast<int>(i));
          pair.overlap.push_back(std::max(0.0, -d));
        }
        pair.anchors.resize(pair.points.size());
        if (!pair.points.empty()) pairs_[a].push_back(std::move(pair));
      }
    }
  }

  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& forces, SimTK::Vector_<SimTK::Vec3>&,
                 SimTK::Vector&) const override {
    const Motion m = motion(state);
    visit(*this, m, [&](const Touch* t, const Anchor& anchor) {
      if (!t) return;
      const Eigen::Vector3d f = force(*t, anchor, m.pose);
      apply(t->a, t->p, f, m.pose, forces);
      if (t->b != SIZE_MAX && !parts_[t->b].fixed) apply(t->b, t->p, -f, m.pose, forces);
    });
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

  /// After an integrator step: a point that has just touched is anchored where it is, one whose spring is beyond the
  /// Coulomb limit is dragged to it, one that no longer presses lets go. Neither changes the force much, so the
  /// integrator sees a continuous force.
  void update_anchors(const SimTK::State& state) {
    const Motion m = motion(state);
    visit(*this, m, [&](const Touch* touch, Anchor& anchor) {
      const double fn = touch ? normal_force(*touch) : 0.0;
      if (fn <= 0) {
        anchor.set = false;
        return;
      }
      const Touch& t = *touch;
      const Eigen::Isometry3d& frame = t.b == SIZE_MAX ? kWorld : m.pose[t.b];
      if (!anchor.set) {
        anchor.at = frame.inverse() * t.p;
        anchor.set = true;
        return;
      }
      const Eigen::Vector3d stretch = tangential(t.p - frame * anchor.at, t.n);
      const double limit = o_.static_friction * fn / (o_.friction_stiffness * stiffness(t));
      if (stretch.norm() > limit) anchor.at = frame.inverse() * (t.p - stretch * (limit / stretch.norm()));
    });
  }

 private:
  struct Anchor {
    Eigen::Vector3d at = Eigen::Vector3d::Zero();  // in the partner's body frame (world: the table, a held part)
    bool set = false;
  };
  struct Pair {
    std::size_t b;                // the partner part
    std::vector<int> points;      // indices into the free part's points
    std::vector<double> overlap;  // how deep each point starts inside the partner, m
    std::vector<Anchor> anchors;  // per point
  };
  // One touching point: free part a against partner b (SIZE_MAX: the table), world point, relative velocity, normal
  // (out of the partner), depth, the area it stands for and its share of the stiffness.
  struct Touch {
    std::size_t a, b;
    Eigen::Vector3d p, vrel, n;
    double depth, area, share;
  };
  struct Motion {
    std::vector<Eigen::Isometry3d> pose;
    std::vector<Eigen::Vector3d> w, v;
  };
  inline static const Eigen::Isometry3d kWorld = Eigen::Isometry3d::Identity();

  Motion motion(const SimTK::State& state) const {
    Motion m{std::vector<Eigen::Isometry3d>(parts_.size()), std::vector<Eigen::Vector3d>(parts_.size()),
             std::vector<Eigen::Vector3d>(parts_.size())};
    for (std::size_t i = 0; i < parts_.size(); ++i) {
      m.pose[i] = detail::from_simtk(parts_[i].body.getBodyTransform(state));
      const SimTK::SpatialVec& V = parts_[i].body.getBodyVelocity(state);
      m.w[i] = Eigen::Vector3d(V[0][0], V[0][1], V[0][2]);
      m.v[i] = Eigen::Vector3d(V[1][0], V[1][1], V[1][2]);
    }
    return m;
  }

  // Calls f(touch, anchor) for every point that may touch, in a fixed order (the table first); touch is null where
  // the point is not in contact. Self is FieldContact or const FieldContact (then the anchors are const).
  template <class Self, class F>
  static void visit(Self& self, const Motion& m, F&& f) {
    Eigen::Vector3d grad;
    for (std::size_t a = 0; a < self.parts_.size(); ++a) {
      const SimPart& pa = self.parts_[a];
      if (pa.fixed) continue;
      for (std::size_t i = 0; i < pa.points.size(); ++i) {
        const Eigen::Vector3d p = m.pose[a] * pa.points[i];
        if (p.z() >= self.table_z_) {
          f(nullptr, self.table_anchors_[a][i]);
          continue;
        }
        const Eigen::Vector3d va = m.v[a] + m.w[a].cross(p - m.pose[a].translation());
        const Touch t{a, SIZE_MAX, p, va, Eigen::Vector3d::UnitZ(), self.table_z_ - p.z(), pa.areas[i], 1.0};
        f(&t, self.table_anchors_[a][i]);
      }
      for (auto& pair : self.pairs_[a]) {
        const SimPart& pb = self.parts_[pair.b];
        const Eigen::Isometry3d field_pose = m.pose[pair.b] * pb.body_from_mesh;
        const Eigen::Isometry3d to_field = field_pose.inverse() * m.pose[a];
        const planner::Aabb& box = pb.field->box();
        for (std::size_t n = 0; n < pair.points.size(); ++n) {
          const int i = pair.points[n];
          const Eigen::Vector3d q = to_field * pa.points[static_cast<std::size_t>(i)];
          const bool in_box = ((q.array() >= box.min.array()) && (q.array() <= box.max.array())).all();
          // A point that starts inside the partner (tessellated curved faces overlap where the true surfaces touch)
          // presses only beyond its starting depth.
          const double d = in_box ? pb.field->sample(q, grad) + pair.overlap[n] : 1.0;
          if (d >= 0 || grad.squaredNorm() == 0) {
            f(nullptr, pair.anchors[n]);
            continue;
          }
          const Eigen::Vector3d p = m.pose[a] * pa.points[static_cast<std::size_t>(i)];
          const Eigen::Vector3d va = m.v[a] + m.w[a].cross(p - m.pose[a].translation());
          const Eigen::Vector3d vb = m.v[pair.b] + m.w[pair.b].cross(p - m.pose[pair.b].translation());
          // Between two free parts both sample each other: each side carries half the stiffness.
          const Touch t{a, pair.b, p, va - vb, field_pose.linear() * grad.normalized(), -d,
                        pa.areas[static_cast<std::size_t>(i)], pb.fixed ? 1.0 : 0.5};
          f(&t, pair.anchors[n]);
        }
      }
    }
  }

  static Eigen::Vector3d tangential(const Eigen::Vector3d& x, const Eigen::Vector3d& n) { return x - x.dot(n) * n; }
  double stiffness(const Touch& t) const { return o_.field_stiffness * t.area * t.share; }
  double normal_force(const Touch& t) const { return stiffness(t) * (t.depth - o_.damping_time * t.vrel.dot(t.n)); }

  // The force on part a at the point: normal pressure, and the anchor's spring (with the same damping time) within
  // the Coulomb limit.
  Eigen::Vector3d force(const Touch& t, const Anchor& anchor, const std::vector<Eigen::Isometry3d>& pose) const {
    const double fn = normal_force(t);
    if (fn <= 0) return Eigen::Vector3d::Zero();
    const double k = o_.friction_stiffness * stiffness(t);
    Eigen::Vector3d ft = -k * o_.damping_time * tangential(t.vrel, t.n);
    if (anchor.set) {
      const Eigen::Isometry3d& frame = t.b == SIZE_MAX ? kWorld : pose[t.b];
      ft -= k * tangential(t.p - frame * anchor.at, t.n);
    }
    const double limit = o_.static_friction * fn;
    if (ft.norm() > limit) ft *= limit / ft.norm();
    return fn * t.n + ft;
  }
  void apply(std::size_t i, const Eigen::Vector3d& p, const Eigen::Vector3d& f,
             const std::vector<Eigen::Isometry3d>& pose, SimTK::Vector_<SimTK::SpatialVec>& forces) const {
    const Eigen::Vector3d t = (p - pose[i].translation()).cross(f);
    forces[parts_[i].body.getMobilizedBodyIndex()] +=
        SimTK::SpatialVec(SimTK::Vec3(t.x(), t.y(), t.z()), SimTK::Vec3(f.x(), f.y(), f.z()));
  }

  const std::vector<SimPart>& parts_;
  double table_z_;
  StabilityOptions o_;
  std::vector<std::vector<Pair>> pairs_;             // per free part
  std::vector<std::vector<Anchor>> table_anchors_;  // per free part, per point
};

}  // namespace

StabilityReport simulate_stability(const std::vector<PlacedPart>& parts, double table_z,
                                   const StabilityOptions& options, const planner::CancelToken& cancel) {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter(system);
  SimTK::GeneralForceSubsystem forces(system);
  SimTK::Force::Gravity gravity(forces, matter, -SimTK::ZAxis, kGravity);
  const bool mesh_model = options.model == ContactModel::Mesh;
  std::optional<SimTK::ContactTrackerSubsystem> tracker;
  std::optional<SimTK::CompliantContactSubsystem> contact;
  const SimTK::ContactMaterial material(options.stiffness, options.dissipation, options.static_friction,
                                        options.dynamic_friction);
  SimTK::Body& ground = matter.updGround().updBody();
  if (mesh_model) {
    tracker.emplace(system);
    contact.emplace(system, *tracker);
    contact->setTransitionVelocity(options.transition_velocity);
    // The table: Simbody's half-space is x > 0 of its frame; turn +x to world −z.
    ground.addContactSurface(SimTK::Transform(SimTK::Rotation(M_PI / 2, SimTK::YAxis), SimTK::Vec3(0, 0, table_z)),
                             SimTK::ContactSurface(SimTK::ContactGeometry::HalfSpace(), material, options.thickness));
  }

  std::vector<SimPart> sim;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const PlacedPart& p = parts[i];
    if (!p.part) throw InputError("stability: placed part " + std::to_string(i) + " has no part");
    const planner::Inertial in = solid_inertial(p.part->mesh, options.density);
    // Body frame at the centre of mass with world axes: small numbers in the mesh, rotations measured from identity.
    Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
    body.translation() = p.pose * in.com;
    SimPart s{i, p.fixed, matter.Ground(), body, body.inverse() * p.pose, nullptr, {}, {}, {}};
    for (const auto& v : p.part->mesh.vertices) s.world_box.extend(p.pose * v);
    if (mesh_model) {
      const planner::TriMesh refined = split_long_edges(p.part->mesh, options.max_edge);
      SimTK::ContactSurface surface(contact_mesh(p.part->id, refined, s.body_from_mesh, options.contact_inset),
                                    material, options.thickness);
      if (p.fixed) {
        // Held parts are part of Ground: they push on the free parts but never on the table or each other.
        ground.addContactSurface(to_simtk(body), surface);
      } else {
        SimTK::Body::Rigid rigid(to_simtk(in.transformed(s.body_from_mesh)));
        rigid.addContactSurface(SimTK::Transform(), surface);
        s.body = SimTK::MobilizedBody::Free(matter.Ground(), to_simtk(body), rigid, SimTK::Transform());
      }
    } else {
      s.field = std::make_shared<detail::DistanceField>(p.part->mesh, options.field_cell, options.field_band);
      if (p.fixed) s.body_from_mesh = p.pose;  // its body is Ground
      if (!p.fixed) {
        sample_points(p.part->id, p.part->mesh, s.body_from_mesh, options.contact_inset, options.sample_spacing,
                      options.max_points, s.points, s.areas);
        s.body = SimTK::MobilizedBody::Free(matter.Ground(), to_simtk(body),
                                            SimTK::Body::Rigid(to_simtk(in.transformed(s.body_from_mesh))),
                                            SimTK::Transform());
      }
    }
    sim.push_back(std::move(s));
  }
  FieldContact* field_contact = nullptr;  // owned by the force subsystem
  if (!mesh_model) {
    field_contact = new FieldContact(sim, table_z, options);
    SimTK::Force::Custom(forces, field_contact);
  }

  // The settle and drift bounds, asked while the run goes (to stop once decided) and for the verdict.
  const auto settles_too_far = [&](const PartStability& m) {
    return m.settle_distance > options.settle_distance || m.settle_rotation > options.settle_rotation;
  };
  const auto drifts_too_far = [&](const PartStability& m) {
    return m.drift_distance > options.drift_distance || m.drift_rotation > options.drift_rotation;
  };
  StabilityReport report;
  for (const PlacedPart& p : parts) {
    PartStability ps;
    ps.id = p.part->id;
    ps.fixed = p.fixed;
    report.parts.push_back(ps);
  }
  if (std::any_of(sim.begin(), sim.end(), [](const SimPart& s) { return !s.fixed; })) {
    system.realizeTopology();
    SimTK::State state = system.getDefaultState();
    SimTK::CPodesIntegrator integrator(system, SimTK::CPodes::BDF, SimTK::CPodes::Newton);
    integrator.setAccuracy(options.accuracy);
    integrator.setReturnEveryInternalStep(true);
    integrator.initialize(state);
    const auto samples = static_cast<std::size_t>(std::ceil(options.duration / options.sample_interval - 1e-9));
    const auto window = static_cast<std::size_t>(std::ceil(options.rest_time / options.sample_interval - 1e-9));
    const double span = static_cast<double>(window) * options.sample_interval;
    // Per free part: its poses at the last samples (to tell a part at rest from one still moving), and its pose at
    // first rest.
    std::vector<std::vector<Eigen::Isometry3d>> history(sim.size());
    std::vector<Eigen::Isometry3d> rest_pose(sim.size(), Eigen::Isometry3d::Identity());
    for (std::size_t i = 1; i <= samples; ++i) {
      cancel.throw_if_cancelled();
      const double t = std::min(options.duration, static_cast<double>(i) * options.sample_interval);
      while (integrator.getTime() < t) {
        integrator.stepTo(t);  // one internal step at a time: the friction anchors move between steps
        if (field_contact) field_contact->update_anchors(integrator.getState());
      }
      const SimTK::State& s = integrator.getState();
      bool decided = false, all_rested = true;
      double last_rest = 0.0;
      for (const SimPart& f : sim) {
        if (f.fixed) continue;
        const Eigen::Isometry3d now = from_simtk(f.body.getBodyTransform(s));
        const SimTK::SpatialVec& V = f.body.getBodyVelocity(s);
        PartStability& m = report.parts[f.index];
        m.speed = V[1].norm();
        m.angular_speed = V[0].norm();
        auto& h = history[f.index];
        h.push_back(now);
        if (h.size() > window + 1) h.erase(h.begin());
        if (m.rest_time < 0) {
          // At rest: every pose of the last rest_time within what the rest speeds allow of the one now. Not the
          // speeds at the sample: a part chattering in place on stiff contact has them above the rest speeds while it
          // goes nowhere (beam); and not only the window's ends, which a wobble of that period matches (car).
          const bool resting =
              i > window && std::all_of(h.begin(), h.end(), [&](const Eigen::Isometry3d& x) {
                return (now.translation() - x.translation()).norm() < options.rest_speed * span &&
                       planner::rotation_angle_between(now.linear(), x.linear()) < options.rest_angular_speed * span;
              });
          m.settle_distance = (now.translation() - f.start.translation()).norm();
          m.settle_rotation = planner::rotation_angle_between(now.linear(), f.start.linear());
          if (resting) {
            m.rest_time = t;
            rest_pose[f.index] = now;
            decided = decided || settles_too_far(m);
          }
        } else {
          const Eigen::Isometry3d& r = rest_pose[f.index];
          m.drift_distance = std::max(m.drift_distance, (now.translation() - r.translation()).norm());
          m.drift_rotation = std::max(m.drift_rotation, planner::rotation_angle_between(now.linear(), r.linear()));
          decided = decided || drifts_too_far(m);
        }
        all_rested = all_rested && m.rest_time >= 0;
        last_rest = std::max(last_rest, m.rest_time);
      }
      if ((decided && options.stop_when_decided) || (all_rested && t >= last_rest + options.drift_time - 1e-9)) break;
    }
    report.simulated = integrator.getTime();
    report.steps = static_cast<std::size_t>(integrator.getNumStepsTaken());
  }
  report.at_rest = true;
  for (PartStability& m : report.parts) {
    if (m.fixed) continue;
    report.at_rest = report.at_rest && m.rest_time >= 0;
    std::string why;
    if (m.rest_time < 0) {
      m.failed = StabilityBound::Rest;
      why = planner::format("not at rest after %.3g s: moving %.3g mm/s and %.3g deg/s (rest below %.3g mm/s, %.3g deg/s)",
                            report.simulated, m.speed * 1e3, m.angular_speed * 180 / M_PI, options.rest_speed * 1e3,
                            options.rest_angular_speed * 180 / M_PI);
    } else if (settles_too_far(m)) {
      m.failed = StabilityBound::Settle;
      why = planner::format("settles %.3g mm and %.3g deg from its planned pose at %.3g s (bounds %.3g mm, %.3g deg)",
                            m.settle_distance * 1e3, m.settle_rotation * 180 / M_PI, m.rest_time,
                            options.settle_distance * 1e3, options.settle_rotation * 180 / M_PI);
    } else if (drifts_too_far(m)) {
      m.failed = StabilityBound::Drift;
      why = planner::format("drifts %.3g mm and %.3g deg after coming to rest at %.3g s (bounds %.3g mm, %.3g deg)",
                            m.drift_distance * 1e3, m.drift_rotation * 180 / M_PI, m.rest_time,
                            options.drift_distance * 1e3, options.drift_rotation * 180 / M_PI);
    }
    if (!why.empty()) report.reason += (report.reason.empty() ? "" : "; ") + ("part '" + m.id + "' " + why);
  }
  report.stable = report.reason.empty();
  return report;
}

const char* to_string(StabilityBound bound) {
  switch (bound) {
    case StabilityBound::Rest: return "rest";
    case StabilityBound::Settle: return "settle";
    case StabilityBound::Drift: return "drift";
    case StabilityBound::None: break;
  }
  return "";
}

StabilityBound parse_stability_bound(const std::string& name, const std::string& where) {
  for (StabilityBound b : {StabilityBound::None, StabilityBound::Rest, StabilityBound::Settle, StabilityBound::Drift})
    if (name == to_string(b)) return b;
  throw InputError(where + ": expected \"\", \"rest\", \"settle\" or \"drift\", got '" + name + "'");
}

std::vector<std::vector<PlacedPart>> sequence_subassemblies(const planner::Assembly& assembly,
                                                            const planner::SequenceResult& sequence,
                                                            const planner::Workcell& workcell) {
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.translation() = workcell.assembly_centre;
  auto find = [&](const std::string& id) {
    const planner::Part* p = assembly.find(id);
    if (!p) throw InputError("sequence names part '" + id + "', which is not in assembly " + assembly.dir.string());
    return p;
  };
  std::vector<std::vector<PlacedPart>> out;
  std::vector<const planner::Part*> present;
  for (const planner::SequenceStep& step : sequence.steps) {
    if (present.empty()) present.push_back(find(step.hold_part));
    present.push_back(find(step.move_part));
    std::vector<PlacedPart> placed;
    for (const planner::Part* p : present) placed.push_back({p, world, p->id == step.hold_part});
    out.push_back(std::move(placed));
  }
  return out;
}

std::vector<StabilityReport> verify_stability(const std::vector<std::vector<PlacedPart>>& subassemblies, double table_z,
                                              const StabilityOptions& options, planner::Executor& executor,
                                              const planner::CancelToken& cancel) {
  std::vector<StabilityReport> out(subassemblies.size());
  executor.parallel_for(subassemblies.size(), [&](std::size_t i) {
    out[i] = simulate_stability(subassemblies[i], table_z, options, cancel);
  });
  return out;
}

}  // namespace tandem::sim
