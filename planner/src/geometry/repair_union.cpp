// The exact union of a part's overlapping closed pieces (mesh repair, issue #16). Corefinement templates compile for
// about a minute, so they stay in this file alone.
#include "repair_union.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/polygon_mesh_to_polygon_soup.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <numeric>

namespace tandem::planner {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
// Exact constructions: chained booleans on rounded intermediate results produce self-intersections.
using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactMesh = CGAL::Surface_mesh<EK::Point_3>;

ExactMesh to_exact(const TriMesh& m) {
  ExactMesh e;
  std::vector<ExactMesh::Vertex_index> v;
  v.reserve(m.vertices.size());
  for (const auto& p : m.vertices) v.push_back(e.add_vertex(EK::Point_3(p.x(), p.y(), p.z())));
  for (const auto& f : m.faces) e.add_face(v[f[0]], v[f[1]], v[f[2]]);
  return e;
}

}  // namespace

bool unite_closed_meshes(const std::vector<TriMesh>& pieces, TriMesh& out, std::string& error) {
  std::vector<ExactMesh> level;
  level.reserve(pieces.size());
  for (const auto& p : pieces) level.push_back(to_exact(p));
  if (level.empty()) {
    error = "no piece to unite";
    return false;
  }
  // Pairwise rounds rather than one growing accumulator: each boolean then works on meshes of similar size.
  while (level.size() > 1) {
    std::vector<ExactMesh> next;
    for (std::size_t i = 0; i + 1 < level.size(); i += 2) {
      ExactMesh united;
      if (!PMP::corefine_and_compute_union(level[i], level[i + 1], united)) {
        error =
            "the union of the overlapping pieces is not a manifold surface (pieces touching along an edge or at "
            "a vertex only)";
        return false;
      }
      next.push_back(std::move(united));
    }
    if (level.size() % 2) next.push_back(std::move(level.back()));
    level = std::move(next);
  }
  std::vector<EK::Point_3> points;
  std::vector<std::vector<std::size_t>> polygons;
  PMP::polygon_mesh_to_polygon_soup(level[0], points, polygons);
  // Corefinement's output order depends on the process's heap layout (the same triangles, in another order, from
  // another process: a test binary's clips example differed from the CLI's). Vertices sorted by position and faces
  // by their vertices make the mesh the same bytes in any process.
  std::vector<Eigen::Vector3d> coords;
  coords.reserve(points.size());
  for (const auto& p : points)
    coords.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
  std::vector<int> order(coords.size());
  std::iota(order.begin(), order.end(), 0);
  const auto less = [&](int a, int b) {
    return std::lexicographical_compare(coords[a].data(), coords[a].data() + 3, coords[b].data(), coords[b].data() + 3);
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int> rank(coords.size());
  out = {};
  out.vertices.reserve(coords.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    rank[order[i]] = static_cast<int>(i);
    out.vertices.push_back(coords[order[i]]);
  }
  for (const auto& f : polygons) {
    std::array<int, 3> t{rank[f[0]], rank[f[1]], rank[f[2]]};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());  // same orientation, lowest first
    out.faces.push_back(t);
  }
  std::sort(out.faces.begin(), out.faces.end());
  return true;
}

}  // namespace tandem::planner
