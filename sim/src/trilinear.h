#pragma once
// Trilinear interpolation on one grid cell, shared by the distance grids.
#include <Eigen/Core>

namespace tandem::sim::detail {

/// The value at fraction u ∈ [0, 1]³ of a cell from its corners c[x + 2y + 4z], and (when `gradient` is given) the
/// interpolant's gradient in cell units (divide by the spacing for per-metre).
inline double trilinear(const double c[8], const Eigen::Vector3d& u, Eigen::Vector3d* gradient) {
  const double x00 = c[0] + u.x() * (c[1] - c[0]), x10 = c[2] + u.x() * (c[3] - c[2]);
  const double x01 = c[4] + u.x() * (c[5] - c[4]), x11 = c[6] + u.x() * (c[7] - c[6]);
  const double y0 = x00 + u.y() * (x10 - x00), y1 = x01 + u.y() * (x11 - x01);
  if (gradient) {
    const double dx0 = (c[1] - c[0]) + u.y() * ((c[3] - c[2]) - (c[1] - c[0]));
    const double dx1 = (c[5] - c[4]) + u.y() * ((c[7] - c[6]) - (c[5] - c[4]));
    *gradient = Eigen::Vector3d(dx0 + u.z() * (dx1 - dx0), (x10 - x00) + u.z() * ((x11 - x01) - (x10 - x00)), y1 - y0);
  }
  return y0 + u.z() * (y1 - y0);
}

}  // namespace tandem::sim::detail
