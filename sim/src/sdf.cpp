#include "tandem/sim/sdf.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry/solid.h"
#include "trilinear.h"

namespace tandem::sim {
namespace {

constexpr int kCells = 8;              // cells per block edge
constexpr int kNodes = kCells + 1;     // nodes per block edge (blocks share their faces' nodes)
constexpr int kBucket = 4;             // blocks per triangle-bucket edge
constexpr double kUnit = 1e-7;         // fine values are stored in units of 0.1 µm
// Nodes beyond the band keep only their side: outside or inside.
constexpr std::int16_t kFarOut = std::numeric_limits<std::int16_t>::min();
constexpr std::int16_t kFarIn = kFarOut + 1;
constexpr bool far(std::int16_t v) { return v <= kFarIn; }
constexpr std::int32_t kUnknown = -1;   // block not computed yet
constexpr std::int32_t kEmptyOut = -2;  // block computed: no node within the band, all outside
constexpr std::int32_t kEmptyIn = -3;   // ... all inside
constexpr std::int32_t kRefused = -4;   // block needed but over max_blocks

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5). `feature`: 0-2 the vertices
// a, b, c; 3 edge ab, 4 edge bc, 5 edge ca; 6 the face.
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c, int& feature) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return feature = 0, a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return feature = 1, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return feature = 3, Eigen::Vector3d(a + d1 / (d1 - d3) * ab);
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return feature = 2, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return feature = 5, Eigen::Vector3d(a + d2 / (d2 - d6) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return feature = 4, Eigen::Vector3d(b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b));
  const double denom = 1.0 / (va + vb + vc);
  return feature = 6, Eigen::Vector3d(a + ab * (vb * denom) + ac * (vc * denom));
}

}  // namespace

/// The mesh with the angle-weighted pseudonormals of its vertices, edges and faces (Bærentzen & Aanæs 2005): the
/// sign of (p − q)·n at the closest point q of a closed mesh, n the pseudonormal of the feature q lies on, is the
/// side p is on.
struct SignedDistanceField::Mesh {
  std::vector<Eigen::Vector3d> v;
  std::vector<std::array<int, 3>> f;
  std::vector<Eigen::Vector3d> face_n, vertex_n;
  std::vector<std::array<Eigen::Vector3d, 3>> edge_n;  // per face: edges v0v1, v1v2, v2v0
  std::vector<planner::Aabb> face_box;
  std::vector<std::array<int, 3>> neighbour;  // per face: the face across edges v0v1, v1v2, v2v0 (−1: none)

  explicit Mesh(const planner::TriMesh& m) : v(m.vertices), f(m.faces) {
    face_n.resize(f.size());
    vertex_n.assign(v.size(), Eigen::Vector3d::Zero());
    face_box.resize(f.size());
    std::map<std::pair<int, int>, Eigen::Vector3d> edge_sum;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const auto& t = f[i];
      const Eigen::Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
      face_n[i] = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d e1 = v[t[(k + 1) % 3]] - v[t[k]], e2 = v[t[(k + 2) % 3]] - v[t[k]];
        const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
        vertex_n[t[k]] += angle * face_n[i];
        const int a = t[k], b = t[(k + 1) % 3];
        // (an Eigen vector is not zero-initialised: insert zeros explicitly)
        edge_sum.try_emplace({std::min(a, b), std::max(a, b)}, Eigen::Vector3d::Zero()).first->second += face_n[i];
        face_box[i].extend(v[t[k]]);
      }
    }
    edge_n.resize(f.size());
    std::map<std::pair<int, int>, std::array<int, 2>> edge_faces;
    for (std::size_t i = 0; i < f.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const int a = f[i][k], b = f[i][(k + 1) % 3];
        edge_n[i][k] = edge_sum[{std::min(a, b), std::max(a, b)}];
        auto& slot = edge_faces.try_emplace({std::min(a, b), std::max(a, b)}, std::array<int, 2>{-1, -1}).first->second;
        slot[slot[0] < 0 ? 0 : 1] = static_cast<int>(i);
      }
    neighbour.resize(f.size());
    for (std::size_t i = 0; i < f.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const int a = f[i][k], b = f[i][(k + 1) % 3];
        const auto& faces = edge_faces.at({std::min(a, b), std::max(a, b)});
        neighbour[i][k] = faces[0] == static_cast<int>(i) ? faces[1] : faces[0];
      }
  }

  const Eigen::Vector3d& pseudonormal(int face, int feature) const {
    const auto& t = f[face];
    switch (feature) {
      case 0: case 1: case 2: return vertex_n[t[feature]];
      case 3: return edge_n[face][0];
      case 4: return edge_n[face][1];
      case 5: return edge_n[face][2];
      default: return face_n[face];
    }
  }
};

struct SignedDistanceField::Block {
  std::array<std::int16_t, kNodes * kNodes * kNodes> d;
};

SignedDistanceField::SignedDistanceField(const planner::TriMesh& mesh, const SdfOptions& options,
                                         planner::Executor& executor)
    : options_(options), mesh_(std::make_unique<Mesh>(mesh)) {
  if (mesh.faces.empty()) throw planner::InputError("distance field: the mesh has no triangles");
  if (!(options.fine_cell > 0) || !(options.coarse_cell > 0) || !(options.fine_band > options.fine_cell))
    throw planner::InputError("distance field: cells must be positive and the band wider than a fine cell");
  if (options.fine_band / kUnit > 30000) throw planner::InputError("distance field: fine band above 3 mm");
  for (const auto& p : mesh.vertices) box_.extend(p);

  // Coarse grid. Its rows are offset by odd fractions of a cell so that they miss the round coordinates of CAD
  // vertices and edges (a row through an edge meets both its faces and would flip the inside parity twice).
  const double hc = options.coarse_cell;
  coarse_origin_ = box_.min.array() - options.coarse_margin - hc * Eigen::Array3d(0.1234, 0.2718, 0.3141);
  const Eigen::Vector3d extent = box_.max - coarse_origin_ + Eigen::Vector3d::Constant(options.coarse_margin);
  coarse_n_ = (extent / hc).array().ceil().cast<int>() + 1;
  coarse_.assign(static_cast<std::size_t>(coarse_n_.prod()), 0.0f);
  solid_ = std::make_unique<planner::SolidQuery>(mesh);
  const planner::SolidQuery& solid = *solid_;
  const int nx = coarse_n_.x(), ny = coarse_n_.y(), nz = coarse_n_.z();
  executor.parallel_for(static_cast<std::size_t>(ny) * nz, [&](std::size_t row) {
    const int j = static_cast<int>(row % ny), k = static_cast<int>(row / ny);
    const Eigen::Vector3d a = coarse_origin_ + hc * Eigen::Vector3d(0, j, k);
    std::vector<double> crossings;
    std::vector<std::pair<double, double>> on_surface;
    solid.segment_crossings(a, a + Eigen::Vector3d(hc * (nx - 1), 0, 0), crossings, on_surface);
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector3d p = a + Eigen::Vector3d(hc * i, 0, 0);
      // Inside when an odd number of crossings lies before the node (the row starts and ends outside); a row with
      // an odd count grazed an edge or vertex, and its nodes ask the ray-cast inside test.
      const double u = static_cast<double>(i) / (nx - 1);
      const bool inside = crossings.size() % 2 == 0
                              ? (std::lower_bound(crossings.begin(), crossings.end(), u) - crossings.begin()) % 2 == 1
                              : solid.inside(p);
      const double d = solid.distance(p);
      coarse_[(static_cast<std::size_t>(k) * ny + j) * nx + i] = static_cast<float>(inside ? -d : d);
    }
  });

  // Fine band: the index of blocks and the triangle buckets.
  const double h = options.fine_cell, block = kCells * h, band = options.fine_band;
  fine_origin_ = box_.min.array() - band - 2 * h;
  blocks_n_ = ((box_.max.array() + band + 2 * h - fine_origin_.array()) / block).ceil().cast<int>().max(1);
  const std::size_t n_blocks = static_cast<std::size_t>(blocks_n_.prod());
  block_index_ = std::make_unique<std::atomic<std::int32_t>[]>(n_blocks);
  for (std::size_t i = 0; i < n_blocks; ++i) block_index_[i].store(kUnknown, std::memory_order_relaxed);
  blocks_.resize(options.max_blocks);
  buckets_n_ = (blocks_n_.array() + kBucket - 1) / kBucket;
  buckets_.resize(static_cast<std::size_t>(buckets_n_.prod()));
  const double bucket = kBucket * block;
  for (std::size_t t = 0; t < mesh_->f.size(); ++t) {
    const planner::Aabb& b = mesh_->face_box[t];
    // One cell wider than the band, so that nodes on a bucket's faces see every triangle within the band.
    const Eigen::Vector3i lo =
        ((b.min.array() - band - h - fine_origin_.array()) / bucket).floor().cast<int>().max(0);
    const Eigen::Vector3i hi =
        ((b.max.array() + band + h - fine_origin_.array()) / bucket).floor().cast<int>().min(buckets_n_.array() - 1);
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i)
          buckets_[(static_cast<std::size_t>(k) * buckets_n_.y() + j) * buckets_n_.x() + i].push_back(
              static_cast<int>(t));
  }
  find_planes();
}

namespace {

// The plane (unit normal, offset) of a triangle, or nullopt for a degenerate one.
bool plane_of(const std::vector<Eigen::Vector3d>& v, const std::array<int, 3>& t, Eigen::Vector3d& n, double& d) {
  const Eigen::Vector3d c = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
  if (!(c.norm() > 0)) return false;
  n = c.normalized();
  d = n.dot(v[t[0]]);
  return true;
}

bool in_plane(const std::vector<Eigen::Vector3d>& v, const std::array<int, 3>& t, const Eigen::Vector3d& n, double d) {
  Eigen::Vector3d m;
  double e;
  return plane_of(v, t, m, e) && m.dot(n) > 1 - 1e-12 && std::abs(e - d) < 1e-9 &&
         std::abs(n.dot(v[t[0]]) - d) < 1e-9 && std::abs(n.dot(v[t[1]]) - d) < 1e-9 &&
         std::abs(n.dot(v[t[2]]) - d) < 1e-9;
}

}  // namespace

void SignedDistanceField::find_planes() {
  // A bucket is planar when all its triangles (those within the band of it) lie in one plane and every neighbour
  // across their edges does too: no edge of the surface comes within the band, so the distance there is the
  // distance to that plane.
  std::map<std::array<long long, 4>, int> ids;
  bucket_plane_.assign(buckets_.size(), -1);
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    const auto& tris = buckets_[b];
    if (tris.empty()) continue;
    Eigen::Vector3d n;
    double d;
    if (!plane_of(mesh_->v, mesh_->f[static_cast<std::size_t>(tris[0])], n, d)) continue;
    bool planar = true;
    for (const int t : tris) {
      planar = planar && in_plane(mesh_->v, mesh_->f[static_cast<std::size_t>(t)], n, d);
      for (int k = 0; k < 3 && planar; ++k) {
        const int o = mesh_->neighbour[static_cast<std::size_t>(t)][k];
        planar = o >= 0 && in_plane(mesh_->v, mesh_->f[static_cast<std::size_t>(o)], n, d);
      }
      if (!planar) break;
    }
    if (!planar) continue;
    const std::array<long long, 4> key{std::llround(n.x() * 1e6), std::llround(n.y() * 1e6), std::llround(n.z() * 1e6),
                                       std::llround(d * 1e7)};
    bucket_plane_[b] = ids.try_emplace(key, static_cast<int>(ids.size())).first->second;
  }
}

int SignedDistanceField::plane_at(const Eigen::Vector3d& centre, double radius) const {
  const double bucket = kBucket * kCells * options_.fine_cell;
  const Eigen::Array3d lo = (centre.array() - radius - fine_origin_.array()) / bucket;
  const Eigen::Array3d hi = (centre.array() + radius - fine_origin_.array()) / bucket;
  if ((lo < 0).any() || (hi >= buckets_n_.array().cast<double>()).any()) return -1;
  const Eigen::Array3i a = lo.floor().cast<int>(), b = hi.floor().cast<int>();
  int id = -2;
  for (int k = a.z(); k <= b.z(); ++k)
    for (int j = a.y(); j <= b.y(); ++j)
      for (int i = a.x(); i <= b.x(); ++i) {
        const int p = bucket_plane_[(static_cast<std::size_t>(k) * buckets_n_.y() + j) * buckets_n_.x() + i];
        if (p < 0 || (id != -2 && p != id)) return -1;
        id = p;
      }
  return id;
}

SignedDistanceField::~SignedDistanceField() = default;

std::size_t SignedDistanceField::memory_bytes() const {
  std::size_t bytes = coarse_.size() * sizeof(float) + static_cast<std::size_t>(blocks_n_.prod()) * 4 +
                      blocks_.size() * sizeof(void*) + fine_blocks() * sizeof(Block);
  for (const auto& b : buckets_) bytes += b.capacity() * sizeof(int) + sizeof(b);
  return bytes;
}

void SignedDistanceField::compute_block(int bi, int bj, int bk, Block& out) const {
  const double h = options_.fine_cell, band = options_.fine_band;
  const Eigen::Vector3d base = fine_origin_ + (kCells * h) * Eigen::Vector3d(bi, bj, bk);
  const double band2 = band * band;
  std::array<double, kNodes * kNodes * kNodes> best;
  best.fill(band2 * (1 + 1e-9));
  std::array<char, kNodes * kNodes * kNodes> known{};
  out.d.fill(kFarOut);
  const auto& bucket =
      buckets_[(static_cast<std::size_t>(bk / kBucket) * buckets_n_.y() + bj / kBucket) * buckets_n_.x() + bi / kBucket];
  const Eigen::Array3d node_lo = base.array(), node_hi = base.array() + kCells * h;
  for (const int t : bucket) {
    const planner::Aabb& b = mesh_->face_box[t];
    const Eigen::Array3d lo = (b.min.array() - band).max(node_lo), hi = (b.max.array() + band).min(node_hi);
    if ((lo > hi).any()) continue;
    // Rounded with a little slack: the block's last node row lies exactly on node_hi, which (hi − lo) / h can miss.
    const Eigen::Array3i i0 = ((lo - node_lo) / h - 1e-6).ceil().cast<int>().max(0);
    const Eigen::Array3i i1 = ((hi - node_lo) / h + 1e-6).floor().cast<int>().min(kCells);
    const auto& tri = mesh_->f[t];
    const Eigen::Vector3d &a = mesh_->v[tri[0]], &bv = mesh_->v[tri[1]], &c = mesh_->v[tri[2]];
    for (int k = i0.z(); k <= i1.z(); ++k)
      for (int j = i0.y(); j <= i1.y(); ++j)
        for (int i = i0.x(); i <= i1.x(); ++i) {
          const Eigen::Vector3d p = base + h * Eigen::Vector3d(i, j, k);
          int feature = 6;
          const Eigen::Vector3d q = closest_on_triangle(p, a, bv, c, feature);
          const double d2 = (p - q).squaredNorm();
          const int n = (k * kNodes + j) * kNodes + i;
          // Ties go to the lower triangle index (bucket order), so the value does not depend on the visit order.
          if (d2 >= best[n]) continue;
          best[n] = d2;
          const double d = std::sqrt(d2);
          const bool inside = (p - q).dot(mesh_->pseudonormal(t, feature)) < 0;
          out.d[n] = static_cast<std::int16_t>(std::lround((inside ? -d : d) / kUnit));
          known[n] = 1;
        }
  }
  // The side of the nodes beyond the band: a run of such nodes cannot cross the surface (crossing it passes through
  // nodes within the band), so each takes the side of a band node it is connected to; one not connected to any
  // asks the ray test.
  std::array<int, kNodes * kNodes * kNodes> queue;
  int head = 0, tail = 0;
  for (int n = 0; n < kNodes * kNodes * kNodes; ++n)
    if (known[n]) queue[tail++] = n;
  while (head < tail) {
    const int n = queue[head++];
    const int i = n % kNodes, j = (n / kNodes) % kNodes, k = n / (kNodes * kNodes);
    const bool in = far(out.d[n]) ? out.d[n] == kFarIn : out.d[n] < 0;
    const int step[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const auto& st : step) {
      const int a = i + st[0], b = j + st[1], c = k + st[2];
      if (a < 0 || b < 0 || c < 0 || a >= kNodes || b >= kNodes || c >= kNodes) continue;
      const int m = (c * kNodes + b) * kNodes + a;
      if (known[m]) continue;
      known[m] = 1;
      out.d[m] = in ? kFarIn : kFarOut;
      queue[tail++] = m;
    }
  }
  if (tail == 0) {
    // No node within the band: the surface does not enter the block, which lies on one side.
    out.d.fill(side_of(base + 0.5 * kCells * h * Eigen::Vector3d::Ones()) ? kFarIn : kFarOut);
    return;
  }
  for (int n = 0; n < kNodes * kNodes * kNodes; ++n)
    if (!known[n]) {
      const int i = n % kNodes, j = (n / kNodes) % kNodes, k = n / (kNodes * kNodes);
      out.d[n] = side_of(base + h * Eigen::Vector3d(i, j, k)) ? kFarIn : kFarOut;
    }
}

bool SignedDistanceField::side_of(const Eigen::Vector3d& p) const {
  // The nearest coarse node's side is exact (row parity) and is p's when p lies within that node's distance.
  const double hc = options_.coarse_cell;
  const Eigen::Vector3d g = (p - coarse_origin_) / hc;
  const Eigen::Array3i n = g.array().round().cast<int>();
  if ((n >= 0).all() && (n < coarse_n_.array()).all()) {
    const double node = coarse_[(static_cast<std::size_t>(n.z()) * coarse_n_.y() + n.y()) * coarse_n_.x() + n.x()];
    if (std::abs(node) > hc * (g.array() - n.cast<double>()).matrix().norm()) return node < 0;
  } else {
    return false;  // outside the coarse grid, which covers the mesh's box
  }
  return solid_->inside(p);
}

std::int32_t SignedDistanceField::block(int bi, int bj, int bk) const {
  std::atomic<std::int32_t>& slot =
      block_index_[(static_cast<std::size_t>(bk) * blocks_n_.y() + bj) * blocks_n_.x() + bi];
  std::int32_t id = slot.load(std::memory_order_acquire);
  if (id != kUnknown) return id;
  std::lock_guard<std::mutex> lock(compute_);
  id = slot.load(std::memory_order_acquire);
  if (id != kUnknown) return id;
  auto fresh = std::make_unique<Block>();
  compute_block(bi, bj, bk, *fresh);
  const bool any = std::any_of(fresh->d.begin(), fresh->d.end(), [](std::int16_t v) { return !far(v); });
  if (!any) {
    id = fresh->d[0] == kFarIn ? kEmptyIn : kEmptyOut;
  } else if (blocks_used_.load(std::memory_order_relaxed) >= blocks_.size()) {
    refused_.fetch_add(1, std::memory_order_relaxed);
    id = kRefused;
  } else {
    id = static_cast<std::int32_t>(blocks_used_.load(std::memory_order_relaxed));
    blocks_[static_cast<std::size_t>(id)] = std::move(fresh);
    blocks_used_.fetch_add(1, std::memory_order_relaxed);
  }
  slot.store(id, std::memory_order_release);
  return id;
}

double SignedDistanceField::coarse_at(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
  const double hc = options_.coarse_cell;
  const Eigen::Vector3d g = (p - coarse_origin_) / hc;
  const Eigen::Array3i c = g.array().floor().cast<int>();
  if ((c < 0).any() || (c >= coarse_n_.array() - 1).any()) {
    // Outside the coarse grid: the distance to the mesh's box bounds the distance to the mesh.
    const Eigen::Vector3d out = (box_.min - p).cwiseMax(p - box_.max).cwiseMax(0.0);
    if (gradient) *gradient = (p - 0.5 * (box_.min + box_.max)).normalized();
    return out.norm();
  }
  const int nx = coarse_n_.x(), ny = coarse_n_.y();
  auto at = [&](int di, int dj, int dk) {
    return static_cast<double>(coarse_[(static_cast<std::size_t>(c.z() + dk) * ny + c.y() + dj) * nx + c.x() + di]);
  };
  const double corners[8] = {at(0, 0, 0), at(1, 0, 0), at(0, 1, 0), at(1, 1, 0),
                             at(0, 0, 1), at(1, 0, 1), at(0, 1, 1), at(1, 1, 1)};
  const double value = detail::trilinear(corners, g - c.cast<double>().matrix(), gradient);
  // The nearest node's exact distance less the way to it is a lower bound (distance is 1-Lipschitz); the sign is
  // the interpolated one.
  const Eigen::Array3i n = g.array().round().cast<int>().min(coarse_n_.array() - 1);
  const double node = coarse_[(static_cast<std::size_t>(n.z()) * ny + n.y()) * nx + n.x()];
  const double bound = std::max(0.0, std::abs(node) - hc * (g.array() - n.cast<double>()).matrix().norm());
  return value < 0 ? -bound : bound;
}

double SignedDistanceField::lower_bound(const Eigen::Vector3d& p) const {
  // The nearest coarse node's exact distance less the way to it (distance is 1-Lipschitz).
  const double inv = 1.0 / options_.coarse_cell;
  const double gx = (p.x() - coarse_origin_.x()) * inv, gy = (p.y() - coarse_origin_.y()) * inv,
               gz = (p.z() - coarse_origin_.z()) * inv;
  const long nx = std::lround(gx), ny = std::lround(gy), nz = std::lround(gz);
  if (nx < 0 || ny < 0 || nz < 0 || nx >= coarse_n_.x() || ny >= coarse_n_.y() || nz >= coarse_n_.z())
    return ((box_.min - p).cwiseMax(p - box_.max).cwiseMax(0.0)).norm();
  const double node = coarse_[(static_cast<std::size_t>(nz) * coarse_n_.y() + ny) * coarse_n_.x() + nx];
  const double ex = gx - nx, ey = gy - ny, ez = gz - nz;
  return std::max(0.0, std::abs(node) - options_.coarse_cell * std::sqrt(ex * ex + ey * ey + ez * ez));
}

SdfSample SignedDistanceField::query(const Eigen::Vector3d& p, double far_at, SdfCursor* cursor) const {
  const double inv = 1.0 / options_.fine_cell, h = options_.fine_cell;
  const double gx = (p.x() - fine_origin_.x()) * inv, gy = (p.y() - fine_origin_.y()) * inv,
               gz = (p.z() - fine_origin_.z()) * inv;
  SdfSample s;
  // Beyond the band the fine grid still knows the side and that the distance is at least band − one cell diagonal
  // (a bound of 0 would freeze an approaching point: a speculative contact lets it close only the distance it is
  // given); outside the fine grid the point is outside, farther from the mesh's box than the band.
  double floor = 0.0;
  int side = 0;  // +1 outside, −1 inside, 0 unknown (a refused block: the coarse grid decides)
  const int cx = static_cast<int>(std::floor(gx)), cy = static_cast<int>(std::floor(gy)),
            cz = static_cast<int>(std::floor(gz));
  const int bx = cx >> 3, by = cy >> 3, bz = cz >> 3;  // kCells = 8
  if (cx >= 0 && cy >= 0 && cz >= 0 && bx < blocks_n_.x() && by < blocks_n_.y() && bz < blocks_n_.z()) {
    std::int32_t id;
    const Block* data;
    if (cursor && cursor->block.x() == bx && cursor->block.y() == by && cursor->block.z() == bz) {
      id = cursor->id;
      data = static_cast<const Block*>(cursor->data);
    } else {
      id = block(bx, by, bz);
      data = id >= 0 ? blocks_[static_cast<std::size_t>(id)].get() : nullptr;
      if (cursor) *cursor = {Eigen::Array3i(bx, by, bz), id, data};
    }
    if (id == kEmptyOut || id == kEmptyIn) {
      floor = options_.fine_band - std::sqrt(3.0) * h;
      side = id == kEmptyIn ? -1 : 1;
    } else if (id >= 0) {
      const int n0 = ((cz & 7) * kNodes + (cy & 7)) * kNodes + (cx & 7);
      constexpr int dy = kNodes, dz = kNodes * kNodes;
      const std::int16_t* d = data->d.data() + n0;
      const std::int16_t v[8] = {d[0], d[1], d[dy], d[dy + 1], d[dz], d[dz + 1], d[dz + dy], d[dz + dy + 1]};
      const std::int16_t* outer = std::find_if(v, v + 8, [](std::int16_t x) { return far(x); });
      if (outer == v + 8) {
        const double corners[8] = {double(v[0]), double(v[1]), double(v[2]), double(v[3]),
                                   double(v[4]), double(v[5]), double(v[6]), double(v[7])};
        Eigen::Vector3d grad;
        s.distance = detail::trilinear(corners, Eigen::Vector3d(gx - cx, gy - cy, gz - cz), &grad) * kUnit;
        const double norm = grad.norm();
        s.normal = norm > 0 ? Eigen::Vector3d(grad / norm) : Eigen::Vector3d::UnitZ();
        s.fine = true;
        return s;
      }
      // A cell with a node beyond the band does not cross the surface: the point is on that node's side.
      floor = options_.fine_band - std::sqrt(3.0) * h;
      side = *outer == kFarIn ? -1 : 1;
    }
  } else {
    floor = ((box_.min - p).cwiseMax(p - box_.max).cwiseMax(0.0)).norm();
    side = 1;
  }
  if (far_at > 0 && side > 0 && floor >= far_at) {
    s.distance = floor;
    return s;
  }
  // The coarse bound first; its gradient (outward, as the fine one) only for a point that is a contact.
  if (side == 0) side = coarse_at(p, nullptr) < 0 ? -1 : 1;
  s.distance = side * std::max(lower_bound(p), floor);
  if (far_at > 0 && s.distance >= far_at) return s;
  Eigen::Vector3d grad;
  coarse_at(p, &grad);
  const double norm = grad.norm();
  s.normal = norm > 0 ? Eigen::Vector3d(grad / norm) : Eigen::Vector3d::UnitZ();
  return s;
}

}  // namespace tandem::sim
