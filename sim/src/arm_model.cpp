#include "tandem/sim/arm_model.h"

#include <Simbody.h>

#include "tandem/planner/error.h"

namespace tandem::sim {
namespace {

SimTK::Transform to_simtk(const Eigen::Isometry3d& x) {
  const Eigen::Matrix3d r = x.rotation();
  SimTK::Mat33 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  const Eigen::Vector3d t = x.translation();
  return SimTK::Transform(SimTK::Rotation(m, true), SimTK::Vec3(t.x(), t.y(), t.z()));
}

Eigen::Isometry3d from_simtk(const SimTK::Transform& x) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.linear()(i, j) = x.R()[i][j];
    out.translation()[i] = x.p()[i];
  }
  return out;
}

}  // namespace

struct ArmModel::Impl {
  std::shared_ptr<const planner::RobotModel> robot;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  std::vector<SimTK::MobilizedBody::Pin> pins;
  SimTK::State state;

  void set_q(const planner::JointRef& q) {
    if (q.size() != static_cast<Eigen::Index>(pins.size()))
      throw planner::InputError("ArmModel: expected " + std::to_string(pins.size()) + " joint values, got " +
                                std::to_string(q.size()));
    for (std::size_t i = 0; i < pins.size(); ++i) pins[i].setOneQ(state, 0, q[static_cast<Eigen::Index>(i)]);
    system.realize(state, SimTK::Stage::Position);
  }
};

ArmModel::ArmModel(std::shared_ptr<const planner::RobotModel> robot, const Eigen::Isometry3d& base)
    : impl_(std::make_unique<Impl>()) {
  impl_->robot = std::move(robot);
  // Kinematics only: unit masses keep the system well formed; dynamics use the real inertias later.
  const SimTK::Body::Rigid body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::UnitInertia(1.0)));
  SimTK::MobilizedBody parent = impl_->matter.Ground();
  Eigen::Isometry3d parent_offset = base;  // the first joint hangs from Ground at the base pose
  for (const auto& joint : impl_->robot->joints()) {
    // A Pin turns about its mobilizer z axis: the frames F (on the parent) and M (on the child) map z onto the
    // joint axis, so body = parent · origin · Rot(axis, q).
    const Eigen::Isometry3d align(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), joint.axis));
    impl_->pins.emplace_back(parent, to_simtk(parent_offset * joint.origin * align), body, to_simtk(align));
    parent = impl_->pins.back();
    parent_offset = Eigen::Isometry3d::Identity();
  }
  impl_->system.realizeTopology();
  impl_->state = impl_->system.getDefaultState();
}

ArmModel::~ArmModel() = default;

int ArmModel::dof() const { return static_cast<int>(impl_->pins.size()); }

std::vector<Eigen::Isometry3d> ArmModel::joint_poses(const planner::JointRef& q) {
  impl_->set_q(q);
  std::vector<Eigen::Isometry3d> out;
  for (const auto& pin : impl_->pins) out.push_back(from_simtk(pin.getBodyTransform(impl_->state)));
  return out;
}

Eigen::Isometry3d ArmModel::tip_pose(const planner::JointRef& q) {
  impl_->set_q(q);
  return from_simtk(impl_->pins.back().getBodyTransform(impl_->state)) * impl_->robot->tip_offset();
}

}  // namespace tandem::sim
