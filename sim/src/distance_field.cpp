#include "distance_field.h"

#include "trilinear.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tandem::sim::detail {

DistanceField::DistanceField(const planner::TriMesh& mesh, double cell, double band)
    : solid_(mesh), cell_(cell), band_(band) {
  for (const auto& v : mesh.vertices) box_.extend(v);
  // The grid is offset by odd fractions of a cell so that its rows miss the round coordinates of CAD vertices and
  // edges (a row through an edge meets both its faces and would flip the inside parity twice).
  box_.min.array() -= band + cell + cell * Eigen::Array3d(0.1234, 0.2718, 0.3141);
  box_.max.array() += band + cell;
  const Eigen::Vector3d n = (box_.extent() / cell).array().ceil();
  nx_ = static_cast<int>(n.x()) + 1, ny_ = static_cast<int>(n.y()) + 1, nz_ = static_cast<int>(n.z()) + 1;
  d_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_, std::numeric_limits<float>::quiet_NaN());
  rows_.resize(static_cast<std::size_t>(ny_) * nz_);
  row_done_.assign(rows_.size(), 0);
}

float DistanceField::at(int i, int j, int k) const {
  const std::size_t row = static_cast<std::size_t>(k) * ny_ + j;
  float& d = d_[row * nx_ + i];
  if (!std::isnan(d)) return d;
  const Eigen::Vector3d a = box_.min + cell_ * Eigen::Vector3d(0, j, k);
  if (!row_done_[row]) {
    std::vector<std::pair<double, double>> on_surface;
    solid_.segment_crossings(a, a + Eigen::Vector3d(cell_ * (nx_ - 1), 0, 0), rows_[row], on_surface);
    for (double& u : rows_[row]) u *= nx_ - 1;
    row_done_[row] = 1;
  }
  // Inside when an odd number of crossings lies before the node along its row (the row starts and ends outside
  // the mesh); a row with an odd count grazed an edge or vertex, and its nodes ask the ray-cast inside test.
  const auto& c = rows_[row];
  const Eigen::Vector3d p = a + Eigen::Vector3d(cell_ * i, 0, 0);
  const bool inside = c.size() % 2 == 0
                          ? (std::lower_bound(c.begin(), c.end(), static_cast<double>(i)) - c.begin()) % 2 == 1
                          : solid_.inside(p);
  const double dist = solid_.near_surface(p, band_) ? std::min(solid_.distance(p), band_) : band_;
  d = static_cast<float>(inside ? -dist : dist);
  ++computed_;
  return d;
}

double DistanceField::sample(const Eigen::Vector3d& p, Eigen::Vector3d& gradient) const {
  const Eigen::Vector3d g = (p - box_.min) / cell_;
  const int i = static_cast<int>(std::floor(g.x())), j = static_cast<int>(std::floor(g.y())),
            k = static_cast<int>(std::floor(g.z()));
  if (i < 0 || j < 0 || k < 0 || i >= nx_ - 1 || j >= ny_ - 1 || k >= nz_ - 1) {
    gradient.setZero();
    return band_;
  }
  const double c[8] = {at(i, j, k),         at(i + 1, j, k),         at(i, j + 1, k),     at(i + 1, j + 1, k),
                       at(i, j, k + 1),     at(i + 1, j, k + 1),     at(i, j + 1, k + 1), at(i + 1, j + 1, k + 1)};
  const double value = trilinear(c, g - Eigen::Vector3d(i, j, k), &gradient);
  gradient /= cell_;
  return value;
}

}  // namespace tandem::sim::detail
