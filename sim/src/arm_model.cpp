#include "tandem/sim/arm_model.h"

#include <Simbody.h>

#include <Eigen/Dense>

#include "simbody_arm.h"
#include "tandem/planner/error.h"

namespace tandem::sim {

using detail::from_simtk;
using detail::to_simtk;

struct ArmModel::Impl {
  std::shared_ptr<const planner::RobotModel> robot;
  std::vector<FlangeLoad> loads;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::Force::Gravity gravity{forces, matter, -SimTK::ZAxis, kGravity};
  detail::ArmBodies bodies;
  SimTK::State state;

  void check_size(const planner::JointRef& v, const char* what) const {
    if (v.size() != static_cast<Eigen::Index>(bodies.pins.size()))
      throw planner::InputError(std::string("ArmModel: expected ") + std::to_string(bodies.pins.size()) + " " + what +
                                ", got " + std::to_string(v.size()));
  }
  void set_q(const planner::JointRef& q) {
    check_size(q, "joint values");
    for (std::size_t i = 0; i < bodies.pins.size(); ++i)
      bodies.pins[i].setOneQ(state, 0, q[static_cast<Eigen::Index>(i)]);
    system.realize(state, SimTK::Stage::Position);
  }
};

ArmModel::ArmModel(std::shared_ptr<const planner::RobotModel> robot, const Eigen::Isometry3d& base,
                   std::vector<FlangeLoad> loads)
    : impl_(std::make_unique<Impl>()) {
  impl_->robot = std::move(robot);
  impl_->loads = std::move(loads);
  impl_->bodies = detail::add_arm(impl_->matter, *impl_->robot, base, impl_->loads);
  impl_->system.realizeTopology();
  impl_->state = impl_->system.getDefaultState();
}

ArmModel::~ArmModel() = default;

int ArmModel::dof() const { return static_cast<int>(impl_->bodies.pins.size()); }

std::vector<Eigen::Isometry3d> ArmModel::joint_poses(const planner::JointRef& q) {
  impl_->set_q(q);
  std::vector<Eigen::Isometry3d> out;
  for (const auto& pin : impl_->bodies.pins) out.push_back(from_simtk(pin.getBodyTransform(impl_->state)));
  return out;
}

Eigen::Isometry3d ArmModel::tip_pose(const planner::JointRef& q) {
  impl_->set_q(q);
  return from_simtk(impl_->bodies.pins.back().getBodyTransform(impl_->state)) * impl_->robot->tip_offset();
}

Eigen::VectorXd ArmModel::inverse_dynamics(const planner::JointRef& q, const planner::JointRef& qd,
                                           const planner::JointRef& qdd) {
  impl_->set_q(q);
  impl_->check_size(qd, "joint velocities");
  impl_->check_size(qdd, "joint accelerations");
  SimTK::State& s = impl_->state;
  for (std::size_t i = 0; i < impl_->bodies.pins.size(); ++i)
    impl_->bodies.pins[i].setOneU(s, 0, qd[static_cast<Eigen::Index>(i)]);
  impl_->system.realize(s, SimTK::Stage::Velocity);
  SimTK::Vector udot(dof()), tau;
  for (int i = 0; i < dof(); ++i) udot[i] = qdd[i];
  impl_->matter.calcResidualForceIgnoringConstraints(s, SimTK::Vector(), impl_->gravity.getBodyForces(s), udot, tau);
  Eigen::VectorXd out(dof());
  for (int i = 0; i < dof(); ++i) out[i] = tau[i];
  return out;
}

Eigen::Matrix<double, 6, 6> ArmModel::task_space_inertia(const planner::JointRef& q, const Eigen::Vector3d& point,
                                                        double armature) {
  impl_->set_q(q);
  const int n = dof();
  SimTK::Matrix m, jf;
  impl_->matter.calcM(impl_->state, m);
  const Eigen::Vector3d station = impl_->robot->tip_offset() * point;
  impl_->matter.calcFrameJacobian(impl_->state, impl_->bodies.pins.back().getMobilizedBodyIndex(),
                                  to_simtk(station), jf);
  Eigen::MatrixXd mass(n, n), jac(6, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) mass(i, j) = m(i, j) + (i == j ? armature : 0.0);
  // Simbody's spatial rows are [angular; linear]; Λ here is [linear; angular].
  for (int j = 0; j < n; ++j)
    for (int r = 0; r < 3; ++r) jac(r, j) = jf(3 + r, j), jac(3 + r, j) = jf(r, j);
  const Eigen::Matrix<double, 6, 6> inverse = jac * mass.ldlt().solve(jac.transpose());
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(inverse);
  if (lu.rank() < 6 || lu.rcond() < 1e-9)
    throw planner::InputError("ArmModel: J M⁻¹ Jᵀ is singular at this configuration (" + std::to_string(n) +
                              " joints): no task-space inertia");
  Eigen::Matrix<double, 6, 6> out = lu.inverse();
  return 0.5 * (out + out.transpose());
}

double ArmModel::moving_mass() const {
  double m = 0;
  for (int k = 0; k < impl_->robot->dof(); ++k) m += impl_->robot->body_inertial(k).mass;
  for (const auto& l : impl_->loads) m += l.inertial.mass;
  return m;
}

}  // namespace tandem::sim
