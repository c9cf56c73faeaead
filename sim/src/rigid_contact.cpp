#include "tandem/sim/rigid_contact.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <unordered_map>

#include "tandem/planner/error.h"

namespace tandem::sim {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// A key of a point's grid cell (cells of `size`), for de-duplication.
struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  std::size_t operator()(const CellKey& k) const {
    return static_cast<std::size_t>((k.x * 73856093) ^ (k.y * 19349663) ^ (k.z * 83492791));
  }
};
CellKey cell_of(const Eigen::Vector3d& p, double size) {
  return {static_cast<std::int64_t>(std::floor(p.x() / size)), static_cast<std::int64_t>(std::floor(p.y() / size)),
          static_cast<std::int64_t>(std::floor(p.z() / size))};
}

// Keeps, per cell of `size`, the point nearest the cell's centre (ties: the first offered), in first-offered order.
class CellFilter {
 public:
  explicit CellFilter(double size) : size_(size) {}
  void offer(const Eigen::Vector3d& p) {
    const CellKey k = cell_of(p, size_);
    const Eigen::Vector3d centre = (Eigen::Vector3d(k.x, k.y, k.z).array() + 0.5) * size_;
    const double d = (p - centre).squaredNorm();
    const auto [it, fresh] = index_.try_emplace(k, points_.size());
    if (fresh) {
      points_.push_back(p);
      dist_.push_back(d);
    } else if (d < dist_[it->second]) {
      points_[it->second] = p;
      dist_[it->second] = d;
    }
  }
  std::vector<Eigen::Vector3d> take() { return std::move(points_); }

 private:
  double size_;
  std::unordered_map<CellKey, std::size_t, CellHash> index_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> dist_;
};

SurfacePoints::Sphere sphere_of(const std::vector<Eigen::Vector3d>& pts, int begin, int end) {
  planner::Aabb box;
  for (int i = begin; i < end; ++i) box.extend(pts[static_cast<std::size_t>(i)]);
  SurfacePoints::Sphere s;
  s.centre = 0.5 * (box.min + box.max);
  for (int i = begin; i < end; ++i) s.radius = std::max(s.radius, (pts[static_cast<std::size_t>(i)] - s.centre).norm());
  return s;
}

// Median split of [begin, end) along its box's longest axis; returns the split index.
int split_at_median(std::vector<Eigen::Vector3d>& pts, int begin, int end) {
  planner::Aabb box;
  for (int i = begin; i < end; ++i) box.extend(pts[static_cast<std::size_t>(i)]);
  int axis = 0;
  box.extent().maxCoeff(&axis);
  std::stable_sort(pts.begin() + begin, pts.begin() + end,
                   [axis](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a[axis] < b[axis]; });
  return begin + (end - begin) / 2;
}

void split_clusters(std::vector<Eigen::Vector3d>& pts, int begin, int end, int size, SurfacePoints& out) {
  if (end - begin <= size) {
    SurfacePoints::Sphere c = sphere_of(pts, begin, end);
    c.begin = begin;
    c.end = end;
    out.clusters.push_back(c);
    return;
  }
  const int mid = split_at_median(pts, begin, end);
  split_clusters(pts, begin, mid, size, out);
  split_clusters(pts, mid, end, size, out);
}

void split_groups(std::vector<Eigen::Vector3d>& pts, int begin, int end, int cluster_size, int group_points,
                  SurfacePoints& out) {
  if (end - begin <= group_points) {
    SurfacePoints::Sphere g = sphere_of(pts, begin, end);
    g.begin = static_cast<int>(out.clusters.size());
    split_clusters(pts, begin, end, cluster_size, out);
    g.end = static_cast<int>(out.clusters.size());
    out.groups.push_back(g);
    return;
  }
  const int mid = split_at_median(pts, begin, end);
  split_groups(pts, begin, mid, cluster_size, group_points, out);
  split_groups(pts, mid, end, cluster_size, group_points, out);
}

}  // namespace

std::vector<Eigen::Vector3d> sample_surface(const planner::TriMesh& mesh, const SurfaceSampling& sampling,
                                            const Eigen::Isometry3d& to_body) {
  const auto& v = mesh.vertices;
  std::vector<Eigen::Vector3d> normal(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    normal[f] = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
  }
  // Sharp edges (and boundary edges, which a closed mesh has none of).
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(f));
    }
  const double cos_sharp = std::cos(sampling.sharp_angle);
  CellFilter edge_points(sampling.edge_spacing / 2);
  for (const auto& [e, faces] : edges) {
    if (faces.size() == 2 && normal[faces[0]].dot(normal[faces[1]]) >= cos_sharp) continue;
    const Eigen::Vector3d a = v[e.first], b = v[e.second];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / sampling.edge_spacing)));
    for (int i = 0; i <= n; ++i) edge_points.offer(a + (b - a) * (static_cast<double>(i) / n));
  }
  // Faces: a lattice of half the spacing on every triangle, thinned to one point per cell of spacing/√2.
  CellFilter face_points(sampling.spacing / std::sqrt(2.0));
  const double step = sampling.spacing / 2;
  for (const auto& t : mesh.faces) {
    const Eigen::Vector3d a = v[t[0]], ab = v[t[1]] - a, ac = v[t[2]] - a;
    const double longest = std::max({ab.norm(), ac.norm(), (ac - ab).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(longest / step)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) face_points.offer(a + ab * (static_cast<double>(i) / n) + ac * (static_cast<double>(j) / n));
  }
  std::vector<Eigen::Vector3d> out = edge_points.take();
  for (const auto& p : face_points.take()) out.push_back(p);
  for (auto& p : out) p = to_body * p;
  return out;
}

namespace {

// The vertices of the convex hull of a cluster's points when they lie in one plane (within 0.1 µm), as indices into
// `pts` (Andrew's monotone chain in the plane); empty when they do not.
std::vector<int> planar_hull(const std::vector<Eigen::Vector3d>& pts, int begin, int end) {
  const int n = end - begin;
  if (n < 3) {
    std::vector<int> all;
    for (int i = begin; i < end; ++i) all.push_back(i);
    return all;
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int i = begin; i < end; ++i) centre += pts[static_cast<std::size_t>(i)];
  centre /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i = begin; i < end; ++i) {
    const Eigen::Vector3d d = pts[static_cast<std::size_t>(i)] - centre;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d normal = es.eigenvectors().col(0), u = es.eigenvectors().col(2), v = normal.cross(u);
  for (int i = begin; i < end; ++i)
    if (std::abs(normal.dot(pts[static_cast<std::size_t>(i)] - centre)) > 1e-7) return {};
  std::vector<std::pair<Eigen::Vector2d, int>> q;
  for (int i = begin; i < end; ++i) {
    const Eigen::Vector3d d = pts[static_cast<std::size_t>(i)] - centre;
    q.push_back({Eigen::Vector2d(d.dot(u), d.dot(v)), i});
  }
  std::sort(q.begin(), q.end(), [](const auto& a, const auto& b) {
    return a.first.x() < b.first.x() || (a.first.x() == b.first.x() && a.first.y() < b.first.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<std::pair<Eigen::Vector2d, int>> h(2 * q.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    while (k >= 2 && cross(h[k - 2].first, h[k - 1].first, q[i].first) <= 1e-14) --k;
    h[k++] = q[i];
  }
  for (std::size_t i = q.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2].first, h[k - 1].first, q[i].first) <= 1e-14) --k;
    h[k++] = q[i];
  }
  std::vector<int> out;
  for (std::size_t i = 0; i + 1 < k; ++i) out.push_back(h[i].second);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

SurfacePoints cluster_points(std::vector<Eigen::Vector3d> points, int cluster_size, int group_size) {
  SurfacePoints out;
  cluster_size = std::max(1, cluster_size);
  if (!points.empty())
    split_groups(points, 0, static_cast<int>(points.size()), cluster_size, cluster_size * std::max(1, group_size), out);
  for (const auto& p : points) {
    out.max_radius = std::max(out.max_radius, p.norm());
    out.box.extend(p);
  }
  out.hull_begin.push_back(0);
  for (const auto& c : out.clusters) {
    const std::vector<int> h = planar_hull(points, c.begin, c.end);
    out.hull.insert(out.hull.end(), h.begin(), h.end());
    out.hull_begin.push_back(static_cast<int>(out.hull.size()));
  }
  out.points = std::move(points);
  return out;
}

Matrix6d spatial_inertia(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia_com) {
  const Eigen::Matrix3d c = skew(com);
  Matrix6d m;
  m.topLeftCorner<3, 3>() = mass * Eigen::Matrix3d::Identity();
  m.topRightCorner<3, 3>() = -mass * c;
  m.bottomLeftCorner<3, 3>() = mass * c;
  m.bottomRightCorner<3, 3>() = inertia_com - mass * c * c;
  return m;
}

RigidBody make_body(SurfacePoints surface, const Matrix6d& inertia, double mass, const Eigen::Vector3d& com) {
  const Eigen::LLT<Matrix6d> llt(0.5 * (inertia + inertia.transpose()));
  if (llt.info() != Eigen::Success || !inertia.allFinite())
    throw planner::InputError("rigid body: the spatial inertia is not symmetric positive definite");
  RigidBody b;
  b.surface = std::move(surface);
  b.inertia = inertia;
  b.inverse_inertia = llt.solve(Matrix6d::Identity());
  b.mass = mass;
  b.com = com;
  return b;
}

namespace {

nlohmann::json contacts_json(const std::vector<Contact>& contacts) {
  nlohmann::json out = nlohmann::json::array();
  for (const Contact& c : contacts)
    out.push_back({c.point.x(), c.point.y(), c.point.z(), c.normal.x(), c.normal.y(), c.normal.z(), c.distance,
                   c.impulse, c.tag, c.point_index, c.exact});
  return out;
}

std::vector<Contact> contacts_from_json(const nlohmann::json& j) {
  std::vector<Contact> out;
  for (const auto& c : j) {
    const auto d = [&](int k) { return c.at(k).get<double>(); };
    out.push_back({{d(0), d(1), d(2)}, {d(3), d(4), d(5)}, d(6), d(7), c.at(8).get<int>(), c.at(9).get<int>(),
                   c.at(10).get<bool>()});
  }
  return out;
}

}  // namespace

nlohmann::json ContactWorkspace::to_json() const {
  std::vector<double> points;
  for (const auto& p : detected_point_) points.insert(points.end(), {p.x(), p.y(), p.z()});
  return {{"travel", travel_},
          {"detected_travel", detected_travel_},
          {"detected_reach", detected_reach_},
          {"detected_distance", detected_distance_},
          {"detected_point", points},
          {"lambda", lambda_},
          {"clear_until", clear_until_},
          {"group_clear_until", group_clear_until_},
          {"contacts", contacts_json(contacts_)},
          {"previous", contacts_json(previous_)},
          {"points_tested", points_tested_}};
}

void ContactWorkspace::from_json(const nlohmann::json& j) {
  try {
    travel_ = j.at("travel").get<double>();
    detected_travel_ = j.at("detected_travel").get<double>();
    detected_reach_ = j.at("detected_reach").get<double>();
    detected_distance_ = j.at("detected_distance").get<std::vector<double>>();
    const auto points = j.at("detected_point").get<std::vector<double>>();
    detected_point_.clear();
    for (std::size_t k = 0; k + 2 < points.size(); k += 3)
      detected_point_.emplace_back(points[k], points[k + 1], points[k + 2]);
    lambda_ = j.at("lambda").get<std::vector<double>>();
    clear_until_ = j.at("clear_until").get<std::vector<double>>();
    group_clear_until_ = j.at("group_clear_until").get<std::vector<double>>();
    contacts_ = contacts_from_json(j.at("contacts"));
    previous_ = contacts_from_json(j.at("previous"));
    points_tested_ = j.at("points_tested").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw planner::InputError(std::string("contact workspace state: ") + e.what());
  }
}

void ContactWorkspace::reset() {
  travel_ = 0.0;
  lambda_.clear();
  detected_travel_ = -1.0;
  clear_until_.clear();
  group_clear_until_.clear();
  contacts_.clear();
  points_tested_ = 0;
}

namespace {

// Reduces contacts[first, end) to at most `limit`, in place: per group of normals within ~18° (at most 16 groups),
// the lowest along the normal and the extremes along eight tangent directions (they span the group's support
// polygon, corners included, so the set stays valid while the body turns a little), then the nearest of those.
// One pass; the kept contacts stay in their order.
void reduce(std::vector<Contact>& contacts, std::size_t first, int limit) {
  const std::size_t n = contacts.size() - first;
  if (static_cast<int>(n) <= limit) return;
  struct Group {
    Eigen::Vector3d normal, t1, t2;
    std::size_t best[9];
    double value[9];
  };
  constexpr std::size_t kMaxGroups = 16, kNone = static_cast<std::size_t>(-1);
  Group groups[kMaxGroups];
  std::size_t ng = 0;
  for (std::size_t i = first; i < contacts.size(); ++i) {
    const Contact& c = contacts[i];
    std::size_t g = kNone, nearest = 0;
    double closest = -2.0;
    for (std::size_t k = 0; k < ng && g == kNone; ++k) {
      const double d = c.normal.dot(groups[k].normal);
      if (d > 0.95) g = k;
      if (d > closest) closest = d, nearest = k;
    }
    if (g == kNone && ng == kMaxGroups) g = nearest;  // all groups taken: join the closest
    if (g == kNone) {
      g = ng++;
      Group& fresh = groups[g];
      fresh.normal = c.normal;
      fresh.t1 = (std::abs(c.normal.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
                     .cross(c.normal)
                     .normalized();
      fresh.t2 = c.normal.cross(fresh.t1);
      std::fill(fresh.best, fresh.best + 9, kNone);
    }
    Group& gr = groups[g];
    // Depth is measured along the group's normal, not by the distance: beyond the fine band distances are lower
    // bounds, and a corner must win over the edge point above it. Ties along a tangent go to the lower point.
    const double a = c.point.dot(gr.t1), b = c.point.dot(gr.t2), low = -1e-3 * c.point.dot(gr.normal);
    const double s[9] = {1e3 * low, a + low, -a + low, b + low, -b + low, a + b + low, -a - b + low, a - b + low,
                         b - a + low};
    for (int k = 0; k < 9; ++k)
      if (gr.best[k] == kNone || s[k] > gr.value[k]) gr.best[k] = i, gr.value[k] = s[k];
  }
  thread_local std::vector<std::size_t> keep;
  keep.clear();
  for (std::size_t g = 0; g < ng; ++g)
    for (std::size_t k : groups[g].best)
      if (k != kNone) keep.push_back(k);
  std::sort(keep.begin(), keep.end());
  keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
  if (static_cast<int>(keep.size()) > limit) {
    std::stable_sort(keep.begin(), keep.end(),
                     [&](std::size_t x, std::size_t y) { return contacts[x].distance < contacts[y].distance; });
    keep.resize(static_cast<std::size_t>(limit));
    std::sort(keep.begin(), keep.end());
  }
  for (std::size_t j = 0; j < keep.size(); ++j) contacts[first + j] = contacts[keep[j]];
  contacts.resize(first + keep.size());
}

// A cluster's contacts are reduced as soon as it is done, so a large flush face does not pile up thousands.
constexpr int kClusterContacts = 9;

struct Row {
  Vector6d j, wj;
  double inv_k = 0;
};

}  // namespace

void ContactWorkspace::detect(const SurfacePoints& surface, const Eigen::Matrix3d& rot, const Eigen::Vector3d& pos,
                              const Reach& reach_of, const std::vector<StaticShape>& shapes,
                              const ContactSettings& settings) {
  ContactWorkspace& ws = *this;
  std::vector<Contact>& contacts = ws.contacts_;
  contacts.clear();
  const std::size_t nc = surface.clusters.size(), ng = surface.groups.size(), ns = shapes.size();
  for (std::size_t s = 0; s < ns; ++s) {
    const StaticShape& shape = shapes[s];
    const Eigen::Matrix3d r_sb = shape.pose.linear().transpose() * rot;
    const Eigen::Vector3d x_sb = shape.pose.linear().transpose() * (pos - shape.pose.translation());
    const double tolerance = shape.field->options().fine_cell;
    SdfCursor cursor;
    double* group_clear = ws.group_clear_until_.data() + s * ng;
    double* cluster_clear = ws.clear_until_.data() + s * nc;
    for (std::size_t g = 0; g < ng; ++g) {
      const SurfacePoints::Sphere& group = surface.groups[g];
      const double group_reach = reach_of(group);
      if (group_clear[g] > ws.travel_ + group_reach) continue;
      const double group_bound = shape.field->lower_bound(r_sb * group.centre + x_sb) - group.radius;
      if (group_bound > group_reach) {
        group_clear[g] = ws.travel_ + group_bound;
        continue;
      }
      double soonest = std::numeric_limits<double>::infinity();
      for (int k = group.begin; k < group.end; ++k) {
        double& clear = cluster_clear[k];
        const SurfacePoints::Sphere& c = surface.clusters[static_cast<std::size_t>(k)];
        const double reach = reach_of(c);
        if (clear <= ws.travel_ + reach) {
          const double bound = shape.field->lower_bound(r_sb * c.centre + x_sb) - c.radius;
          if (bound > reach) {
            clear = ws.travel_ + bound;
          } else {
            double nearest = std::numeric_limits<double>::infinity();
            const std::size_t cluster_first = contacts.size();
            // A planar cluster over a planar stretch of surface: the hull's vertices stand for all its points.
            const int* hull = surface.hull.data() + surface.hull_begin[static_cast<std::size_t>(k)];
            const int hull_size = surface.hull_begin[static_cast<std::size_t>(k) + 1] -
                                  surface.hull_begin[static_cast<std::size_t>(k)];
            const bool flat = hull_size > 0 && shape.field->plane_at(r_sb * c.centre + x_sb, c.radius) >= 0;
            const int count = flat ? hull_size : c.end - c.begin;
            for (int j = 0; j < count; ++j) {
              const int i = flat ? hull[j] : c.begin + j;
              const Eigen::Vector3d& p = surface.points[static_cast<std::size_t>(i)];
              const SdfSample q = shape.field->query(r_sb * p + x_sb, reach, &cursor);
              ++ws.points_tested_;
              nearest = std::min(nearest, q.distance);
              if (q.distance < reach)
                contacts.push_back({rot * p + pos, shape.pose.linear() * q.normal, q.distance, 0.0, shape.tag, i, q.fine});
            }
            clear = ws.travel_ + std::max(0.0, nearest - tolerance);
            reduce(contacts, cluster_first, kClusterContacts);
          }
        }
        soonest = std::min(soonest, clear);
      }
      group_clear[g] = soonest;
    }
  }
  if (settings.ground) {
    // The lowest corner of the body's box bounds every point from below.
    double lowest = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? surface.box.max.x() : surface.box.min.x(),
                                   (c & 2) ? surface.box.max.y() : surface.box.min.y(),
                                   (c & 4) ? surface.box.max.z() : surface.box.min.z());
      lowest = std::min(lowest, rot.row(2).dot(corner));
    }
    if (pos.z() + lowest - settings.ground_z <= reach_of.lin + reach_of.ang * surface.max_radius) {
      for (const SurfacePoints::Sphere& group : surface.groups) {
        if (rot.row(2).dot(group.centre) + pos.z() - group.radius - settings.ground_z > reach_of(group)) continue;
        for (int k = group.begin; k < group.end; ++k) {
          const SurfacePoints::Sphere& c = surface.clusters[static_cast<std::size_t>(k)];
          const double reach = reach_of(c);
          if (rot.row(2).dot(c.centre) + pos.z() - c.radius - settings.ground_z > reach) continue;
          for (int i = c.begin; i < c.end; ++i) {
            const Eigen::Vector3d p = rot * surface.points[static_cast<std::size_t>(i)] + pos;
            const double d = p.z() - settings.ground_z;
            if (d < reach) contacts.push_back({p, Eigen::Vector3d::UnitZ(), d, 0.0, -1, i, true});
          }
        }
      }
    }
  }
  reduce(contacts, 0, settings.max_contacts);
}

void step_body(const RigidBody& body, BodyState& state, const Vector6d& wrench, const std::vector<StaticShape>& shapes,
               const ContactSettings& settings, ContactWorkspace& ws) {
  const double dt = settings.dt;
  const SurfacePoints& surface = body.surface;
  const std::size_t nc = surface.clusters.size(), ng = surface.groups.size(), ns = shapes.size();
  if (ws.clear_until_.size() != nc * ns || ws.group_clear_until_.size() != ng * ns) {
    ws.travel_ = 0.0;
    ws.clear_until_.assign(nc * ns, -1.0);
    ws.group_clear_until_.assign(ng * ns, -1.0);
  }
  const Eigen::Matrix3d& rot = state.rotation;
  const Eigen::Vector3d& pos = state.position;

  // Free motion under the wrench and gravity.
  Vector6d f = wrench;
  if (body.mass > 0 && !settings.gravity.isZero()) {
    const Eigen::Vector3d g = body.mass * settings.gravity;
    f.head<3>() += g;
    f.tail<3>() += (rot * body.com).cross(g);
  }
  Vector6d vel;
  vel << state.velocity, state.angular_velocity;
  vel += dt * (body.inverse_inertia * f);
  // How far a point at distance r from the body origin can move this substep, plus the slop.
  const ContactWorkspace::Reach reach_of{vel.head<3>().norm() * dt + settings.slop, vel.tail<3>().norm() * dt};
  const double reach = reach_of.lin + reach_of.ang * surface.max_radius;

  // Contacts within reach: the last substep's, moved with the body, while it has moved less than they allow and
  // the ones that pushed had exact distances (a lower bound moved along stays a lower bound: a body resting on one
  // would hover).
  std::vector<Contact>& contacts = ws.contacts_;
  ws.points_tested_ = 0;
  const bool exact =
      std::all_of(contacts.begin(), contacts.end(), [](const Contact& c) { return c.exact || c.impulse <= 0; });
  // Every point not collected was at least the detection's smallest reach away.
  if (exact && ws.detected_travel_ >= 0 && ws.travel_ - ws.detected_travel_ + reach <= ws.detected_reach_) {
    for (std::size_t i = 0; i < contacts.size(); ++i) {
      Contact& c = contacts[i];
      c.point = rot * surface.points[static_cast<std::size_t>(c.point_index)] + pos;
      c.distance = ws.detected_distance_[i] + c.normal.dot(c.point - ws.detected_point_[i]);
    }
  } else {
    // Warm start: a contact of the same point on the same shape keeps its impulses.
    ws.previous_.assign(contacts.begin(), contacts.end());
    std::vector<double> previous;
    previous.swap(ws.lambda_);
    ws.detect(surface, rot, pos, ContactWorkspace::Reach{reach_of.lin + settings.reuse_margin, reach_of.ang}, shapes,
              settings);
    ws.lambda_.assign(3 * contacts.size(), 0.0);
    for (std::size_t i = 0; i < contacts.size(); ++i)
      for (std::size_t j = 0; j < ws.previous_.size() && 3 * j + 2 < previous.size(); ++j)
        if (ws.previous_[j].point_index == contacts[i].point_index && ws.previous_[j].tag == contacts[i].tag) {
          std::copy_n(&previous[3 * j], 3, &ws.lambda_[3 * i]);
          break;
        }
    ws.detected_travel_ = ws.travel_;
    ws.detected_reach_ = reach_of.lin + settings.reuse_margin;
    ws.detected_distance_.clear();
    ws.detected_point_.clear();
    for (const Contact& c : contacts) {
      ws.detected_distance_.push_back(c.distance);
      ws.detected_point_.push_back(c.point);
    }
  }

  // Projected Gauss–Seidel on the velocities: per contact a normal row (λ ≥ 0) and two friction rows (|λt| ≤ μλn).
  const std::size_t n = contacts.size();
  if (n > 0) {
    thread_local std::vector<Row> rows;
    thread_local std::vector<double> bias;
    rows.resize(3 * n);
    bias.resize(n);
    std::vector<double>& lambda = ws.lambda_;
    lambda.resize(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const Contact& c = contacts[i];
      const Eigen::Vector3d r = c.point - pos;
      const Eigen::Vector3d& nn = c.normal;
      const Eigen::Vector3d t1 =
          (std::abs(nn.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(nn).normalized();
      const Eigen::Vector3d t2 = nn.cross(t1);
      const Eigen::Vector3d dirs[3] = {nn, t1, t2};
      for (int k = 0; k < 3; ++k) {
        Row& row = rows[3 * i + k];
        row.j << dirs[k], r.cross(dirs[k]);
        row.wj = body.inverse_inertia * row.j;
        row.inv_k = 1.0 / row.j.dot(row.wj);
      }
      bias[i] = c.distance >= 0 ? -c.distance / dt
                                : std::min(-settings.baumgarte * c.distance / dt, settings.max_depenetration);
      for (int k = 0; k < 3; ++k) vel += rows[3 * i + k].wj * lambda[3 * i + k];
    }
    const double mu = settings.friction;
    for (int it = 0; it < settings.iterations; ++it) {
      double change = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const Row& rn = rows[3 * i];
        double& ln = lambda[3 * i];
        const double next = std::max(0.0, ln + (bias[i] - rn.j.dot(vel)) * rn.inv_k);
        vel += rn.wj * (next - ln);
        change = std::max(change, std::abs(next - ln));
        ln = next;
        const Row &r1 = rows[3 * i + 1], &r2 = rows[3 * i + 2];
        double& l1 = lambda[3 * i + 1];
        double& l2 = lambda[3 * i + 2];
        double n1 = l1 - r1.j.dot(vel) * r1.inv_k, n2 = l2 - r2.j.dot(vel) * r2.inv_k;
        const double cap = mu * ln, mag = std::sqrt(n1 * n1 + n2 * n2);
        if (mag > cap) {
          const double scale = mag > 0 ? cap / mag : 0.0;
          n1 *= scale;
          n2 *= scale;
        }
        vel += r1.wj * (n1 - l1) + r2.wj * (n2 - l2);
        change = std::max(change, std::abs(n1 - l1) + std::abs(n2 - l2));
        l1 = n1;
        l2 = n2;
      }
      if (change < settings.tolerance) break;
    }
    for (std::size_t i = 0; i < n; ++i) contacts[i].impulse = lambda[3 * i];
  }

  // Speed caps, then integration.
  const double speed = vel.head<3>().norm(), spin = vel.tail<3>().norm();
  if (speed > settings.max_linear_speed) vel.head<3>() *= settings.max_linear_speed / speed;
  if (spin > settings.max_angular_speed) vel.tail<3>() *= settings.max_angular_speed / spin;
  state.velocity = vel.head<3>();
  state.angular_velocity = vel.tail<3>();
  const Eigen::Vector3d step = state.velocity * dt;
  const double turn = state.angular_velocity.norm() * dt;
  state.position += step;
  if (turn > 0) {
    state.rotation = Eigen::AngleAxisd(turn, state.angular_velocity.normalized()).toRotationMatrix() * state.rotation;
    // Re-orthonormalise: many small rotations drift off SO(3).
    const Eigen::Quaterniond q(state.rotation);
    state.rotation = q.normalized().toRotationMatrix();
  }
  ws.travel_ += step.norm() + turn * surface.max_radius;
}

}  // namespace tandem::sim
