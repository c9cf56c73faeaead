#pragma once
// A signed distance field of one closed mesh for point contact at sub-millimetre clearances (the insertion
// environment, docs/insertion.md): a fine narrow band (0.1 mm nodes) stored sparse in 8³-cell blocks that are
// computed the first time a query reaches them, and a coarse dense grid (2 mm) that bounds the distance everywhere
// else, so a query far from the surface costs one lookup.
#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/mesh.h"
#include "tandem/planner/geometry/solid.h"

namespace tandem::sim {

/// Grid settings of a SignedDistanceField; metres.
struct SdfOptions {
  double fine_cell = 1e-4;    ///< node spacing of the fine band
  double fine_band = 5e-4;    ///< fine nodes farther than this from the surface are not stored
  double coarse_cell = 2e-3;  ///< node spacing of the coarse grid
  double coarse_margin = 2e-2;  ///< the coarse grid covers the mesh's box grown by this much
  /// Most fine blocks kept (1.46 kB each); past it, queries there fall back to the coarse grid and
  /// SignedDistanceField::blocks_refused() counts them.
  std::size_t max_blocks = 200000;
};

/// One answer of SignedDistanceField::query; mesh frame, metres.
struct SdfSample {
  double distance = 0.0;       ///< signed: negative inside; exact to the fine grid when `fine`
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit gradient (outward at the surface)
  bool fine = false;  ///< false: the point is beyond the fine band and `distance` is a lower bound of |distance|
};

/// The fine block a caller's last query fell in: consecutive queries of nearby points skip the block lookup. One
/// per caller and field (not shared between threads).
struct SdfCursor {
  Eigen::Array3i block = Eigen::Array3i::Constant(-1);
  std::int32_t id = -1;
  const void* data = nullptr;
};

/// The signed distance to a closed, outward-oriented triangle mesh (negative inside), in the mesh frame, metres.
/// Fine values are exact point–triangle distances at the nodes (the sign from the closest feature's angle-weighted
/// pseudonormal), interpolated trilinearly; coarse values are exact at their nodes and used as Lipschitz lower
/// bounds. Queries from several threads at once are safe; a fine block is computed once, by the first thread that
/// needs it, and every thread sees the same values whatever the order.
class SignedDistanceField {
 public:
  SignedDistanceField(const planner::TriMesh& mesh, const SdfOptions& options, planner::Executor& executor);
  ~SignedDistanceField();
  SignedDistanceField(const SignedDistanceField&) = delete;
  SignedDistanceField& operator=(const SignedDistanceField&) = delete;

  /// Signed distance and normal at p: fine within the band, else a lower bound of the distance with its sign. A
  /// point known to be at least `far` (> 0) from the surface gets that bound at once, with no normal.
  SdfSample query(const Eigen::Vector3d& p, double far = 0.0, SdfCursor* cursor = nullptr) const;
  /// A lower bound of the unsigned distance from p to the surface, from the coarse grid alone (cheap).
  double lower_bound(const Eigen::Vector3d& p) const;
  /// An id of the plane the surface is near the ball (centre, radius) (mesh frame, m) — every triangle within the
  /// band of it lies in that plane and meets only coplanar neighbours, so the distance there is affine — or −1 when
  /// it is not one plane (or the ball leaves the fine grid). Equal planes have equal ids.
  int plane_at(const Eigen::Vector3d& centre, double radius) const;
  /// The mesh's bounding box (mesh frame).
  const planner::Aabb& box() const { return box_; }
  const SdfOptions& options() const { return options_; }

  /// Bytes held now: coarse grid, block index, triangle buckets and the fine blocks computed so far.
  std::size_t memory_bytes() const;
  /// Fine blocks computed so far (each holds at least one node within the band).
  std::size_t fine_blocks() const { return blocks_used_.load(std::memory_order_relaxed); }
  /// Fine blocks that were needed but not kept because max_blocks was reached.
  std::size_t blocks_refused() const { return refused_.load(std::memory_order_relaxed); }

 private:
  struct Mesh;
  struct Block;
  SdfOptions options_;
  planner::Aabb box_;
  std::unique_ptr<Mesh> mesh_;
  // Coarse grid: exact signed distances at every node of a dense grid.
  Eigen::Vector3d coarse_origin_;
  Eigen::Vector3i coarse_n_;
  std::vector<float> coarse_;
  // Fine band: a dense index of 8³-cell blocks over the mesh's box grown by the band; each block stores its 9³
  // nodes, so one query reads one block.
  Eigen::Vector3d fine_origin_;
  Eigen::Vector3i blocks_n_;
  std::unique_ptr<std::atomic<std::int32_t>[]> block_index_;  // an index into blocks_, or kUnknown, kEmpty*, ...
  mutable std::vector<std::unique_ptr<Block>> blocks_;  // sized max_blocks once: slots are filled, never moved
  // Triangles near each bucket of 4³ blocks, for computing a block.
  Eigen::Vector3i buckets_n_;
  std::vector<std::vector<int>> buckets_;
  std::vector<int> bucket_plane_;  // per bucket: the id of the one plane its triangles lie in, or −1
  mutable std::mutex compute_;
  mutable std::atomic<std::size_t> blocks_used_{0};
  mutable std::atomic<std::size_t> refused_{0};

  std::unique_ptr<planner::SolidQuery> solid_;  // the exact inside test where the grids cannot tell the side
  std::int32_t block(int bi, int bj, int bk) const;
  bool side_of(const Eigen::Vector3d& p) const;  // true: inside
  void find_planes();
  void compute_block(int bi, int bj, int bk, Block& out) const;
  double coarse_at(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const;
};

}  // namespace tandem::sim
