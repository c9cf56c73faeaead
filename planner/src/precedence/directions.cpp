#include <cmath>

#include "tandem/planner/precedence.h"

namespace tandem::planner {

std::vector<Eigen::Vector3d> candidate_directions(const Assembly& assembly, const std::string& part_id,
                                                  const PrecedenceOptions& options) {
  // The reference's axis order (SPEC §2.3): it also breaks ties between equally short removals.
  std::vector<Eigen::Vector3d> dirs{Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                    -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()};
  const std::size_t axes = dirs.size();
  // Fibonacci sphere with enough points that `sphere_directions` of them are more than 10° from every axis: near-
  // duplicates of the axes add cost and no freedom.
  const double cos_skip = std::cos(10.0 * M_PI / 180.0);
  const std::size_t wanted = static_cast<std::size_t>(std::max(0, options.sphere_directions));
  for (std::size_t n = wanted; wanted && dirs.size() < axes + wanted; ++n) {
    dirs.resize(axes);
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (std::size_t i = 0; i < n && dirs.size() < axes + wanted; ++i) {
      const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(n);
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const Eigen::Vector3d d(r * std::cos(golden * static_cast<double>(i)), r * std::sin(golden * static_cast<double>(i)), z);
      bool near_axis = false;
      for (std::size_t k = 0; k < axes; ++k) near_axis |= d.dot(dirs[k]) > cos_skip;
      if (!near_axis) dirs.push_back(d.normalized());
    }
    if (dirs.size() < axes + wanted && n > 16 * wanted + 64) break;  // cannot happen for sane counts; no endless loop
  }
  if (auto it = assembly.directions.find(part_id); it != assembly.directions.end())
    dirs.insert(dirs.end(), it->second.begin(), it->second.end());
  return dirs;
}

}  // namespace tandem::planner
