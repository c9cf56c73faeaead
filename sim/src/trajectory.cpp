#include "tandem/sim/trajectory.h"

#include <algorithm>
#include <cmath>

#include "tandem/planner/error.h"

namespace tandem::sim {

void JointTrajectory::validate(const std::string& where) const {
  using planner::InputError;
  const std::size_t n = times.size();
  if (n < 2) throw InputError(where + ": a trajectory needs at least 2 samples, got " + std::to_string(n));
  const auto dofs = static_cast<Eigen::Index>(joint_names.size());
  auto check = [&](const std::vector<Eigen::VectorXd>& field, const char* name) {
    if (field.size() != n)
      throw InputError(where + ": " + std::to_string(n) + " times but " + std::to_string(field.size()) + " " + name);
    for (std::size_t i = 0; i < n; ++i) {
      if (field[i].size() != dofs)
        throw InputError(where + ", sample " + std::to_string(i) + ": " + name + " has " +
                         std::to_string(field[i].size()) + " values, expected " + std::to_string(dofs) +
                         " (one per joint name)");
      if (!field[i].allFinite())
        throw InputError(where + ", sample " + std::to_string(i) + ": " + name + " not finite");
    }
  };
  check(positions, "positions");
  check(velocities, "velocities");
  check(accelerations, "accelerations");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(times[i])) throw InputError(where + ", sample " + std::to_string(i) + ": time not finite");
    if (i > 0 && !(times[i] > times[i - 1]))
      throw InputError(where + ", sample " + std::to_string(i) + ": time " + std::to_string(times[i]) +
                       " s does not increase (previous " + std::to_string(times[i - 1]) + " s)");
  }
}

JointTrajectory rest_to_rest(const planner::RobotModel& robot, const std::vector<Eigen::VectorXd>& waypoints,
                             double velocity_fraction, double max_acceleration, double rate) {
  if (waypoints.size() < 2) throw planner::InputError("rest_to_rest: needs at least 2 waypoints");
  // Minimum jerk q = q0 + Δ·(10s³ − 15s⁴ + 6s⁵): peak speed 1.875·|Δ|/T, peak acceleration (10/√3)·|Δ|/T².
  constexpr double kPeakV = 1.875, kPeakA = 5.773502691896258;
  JointTrajectory out;
  for (const auto& j : robot.joints()) out.joint_names.push_back(j.name);
  const Eigen::Index n = robot.dof();
  long base = 0;  // samples before this segment: times are exact multiples of 1/rate
  for (std::size_t w = 0; w + 1 < waypoints.size(); ++w) {
    const Eigen::VectorXd& a = waypoints[w];
    const Eigen::VectorXd d = waypoints[w + 1] - a;
    if (a.size() != n || d.size() != n)
      throw planner::InputError("rest_to_rest: waypoint " + std::to_string(w) + " has the wrong number of joints");
    double T = 1.0 / rate;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double vmax = velocity_fraction * robot.joints()[static_cast<std::size_t>(k)].velocity;
      T = std::max({T, kPeakV * std::abs(d[k]) / vmax, std::sqrt(kPeakA * std::abs(d[k]) / max_acceleration)});
    }
    const auto steps = static_cast<long>(std::ceil(T * rate - 1e-9));
    T = static_cast<double>(steps) / rate;
    for (long i = w == 0 ? 0 : 1; i <= steps; ++i) {
      const double s = static_cast<double>(i) / static_cast<double>(steps);
      const double p = s * s * s * (10 - 15 * s + 6 * s * s);
      const double v = 30 * s * s * (1 - 2 * s + s * s) / T;
      const double acc = 60 * s * (1 - 3 * s + 2 * s * s) / (T * T);
      out.times.push_back(static_cast<double>(base + i) / rate);
      out.positions.push_back(a + p * d);
      out.velocities.push_back(v * d);
      out.accelerations.push_back(acc * d);
    }
    base += steps;
  }
  return out;
}

JointTrajectory retimed(const JointTrajectory& t, double factor) {
  JointTrajectory out = t;
  for (std::size_t i = 0; i < t.size(); ++i) {
    out.times[i] = t.times[0] + (t.times[i] - t.times[0]) / factor;
    out.velocities[i] = t.velocities[i] * factor;
    out.accelerations[i] = t.accelerations[i] * factor * factor;
  }
  return out;
}

}  // namespace tandem::sim
