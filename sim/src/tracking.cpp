#include "tandem/sim/tracking.h"

#include <Simbody.h>

#include <algorithm>
#include <cmath>

#include "simbody_arm.h"
#include "tandem/planner/error.h"
#include "tandem/planner/format.h"

namespace tandem::sim {
namespace {

using planner::format;
using planner::InputError;

// The desired motion between samples: per segment the quintic Hermite polynomial matching position, velocity and
// acceleration at both ends, so the reference is C² and its acceleration is the derivative of its velocity.
class Reference {
 public:
  explicit Reference(const JointTrajectory& t) : t_(t) {}

  void at(double time, Eigen::VectorXd& q, Eigen::VectorXd& v, Eigen::VectorXd& a) const {
    const auto& ts = t_.times;
    if (time <= ts.front()) return end(0, q, v, a);
    if (time >= ts.back()) return end(ts.size() - 1, q, v, a);
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(ts.begin(), ts.end(), time) - ts.begin()) - 1;
    const double h = ts[i + 1] - ts[i], s = (time - ts[i]) / h;
    const Eigen::VectorXd &p0 = t_.positions[i], &p1 = t_.positions[i + 1];
    const Eigen::VectorXd v0 = t_.velocities[i] * h, v1 = t_.velocities[i + 1] * h;
    const Eigen::VectorXd a0 = t_.accelerations[i] * (h * h), a1 = t_.accelerations[i + 1] * (h * h);
    const Eigen::VectorXd d = p1 - p0;
    const Eigen::VectorXd c2 = 0.5 * a0;
    const Eigen::VectorXd c3 = 10 * d - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1;
    const Eigen::VectorXd c4 = -15 * d + 8 * v0 + 7 * v1 + 1.5 * a0 - a1;
    const Eigen::VectorXd c5 = 6 * d - 3 * (v0 + v1) - 0.5 * (a0 - a1);
    q = p0 + s * (v0 + s * (c2 + s * (c3 + s * (c4 + s * c5))));
    v = (v0 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))) / h;
    a = (2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))) / (h * h);
  }

 private:
  void end(std::size_t i, Eigen::VectorXd& q, Eigen::VectorXd& v, Eigen::VectorXd& a) const {
    q = t_.positions[i];
    v = t_.velocities[i];
    a = t_.accelerations[i];
  }
  const JointTrajectory& t_;
};

// The arm, its loads, gravity and the computed-torque controller as one Simbody system.
class TrackingSystem {
 public:
  TrackingSystem(const planner::Arm& arm, const std::vector<FlangeLoad>& loads, const JointTrajectory& trajectory,
                 const TrackingOptions& options)
      : robot_(*arm.robot),
        reference_(trajectory),
        kp_(options.bandwidth * options.bandwidth),
        kd_(2 * options.bandwidth) {
    bodies_ = detail::add_arm(matter_, robot_, arm.base, loads);
    SimTK::Force::Custom(forces_, new Controller(*this));
    system_.realizeTopology();
    for (int k = 0; k < robot_.dof(); ++k) effort_.push_back(robot_.joints()[static_cast<std::size_t>(k)].effort);
  }

  SimTK::MultibodySystem& system() { return system_; }
  const std::vector<SimTK::MobilizedBody::Pin>& pins() const { return bodies_.pins; }
  const Reference& reference() const { return reference_; }

  /// Joint torques the controller asks for in `state` (realized to Velocity), before the effort clamp.
  Eigen::VectorXd commanded(const SimTK::State& state) const {
    const int n = robot_.dof();
    Eigen::VectorXd q(n), v(n), a(n);
    reference_.at(state.getTime(), q, v, a);
    SimTK::Vector udot(n), tau;
    for (int k = 0; k < n; ++k) {
      const auto& pin = bodies_.pins[static_cast<std::size_t>(k)];
      udot[k] = a[k] + kp_ * (q[k] - pin.getOneQ(state, 0)) + kd_ * (v[k] - pin.getOneU(state, 0));
    }
    matter_.calcResidualForceIgnoringConstraints(state, SimTK::Vector(), gravity_.getBodyForces(state), udot, tau);
    Eigen::VectorXd out(n);
    for (int k = 0; k < n; ++k) out[k] = tau[k];
    return out;
  }

 private:
  // Applies the commanded torques, clamped at the effort limits as the joint drives would saturate.
  class Controller : public SimTK::Force::Custom::Implementation {
   public:
    explicit Controller(const TrackingSystem& s) : s_(s) {}
    void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>&, SimTK::Vector_<SimTK::Vec3>&,
                   SimTK::Vector& mobility) const override {
      const Eigen::VectorXd tau = s_.commanded(state);
      for (std::size_t k = 0; k < s_.bodies_.pins.size(); ++k) {
        const double limit = s_.effort_[k];
        s_.bodies_.pins[k].applyOneMobilityForce(state, 0, std::clamp(tau[static_cast<Eigen::Index>(k)], -limit, limit),
                                                 mobility);
      }
    }
    SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

   private:
    const TrackingSystem& s_;
  };

  const planner::RobotModel& robot_;
  Reference reference_;
  double kp_, kd_;
  std::vector<double> effort_;
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_{system_};
  SimTK::GeneralForceSubsystem forces_{system_};
  SimTK::Force::Gravity gravity_{forces_, matter_, -SimTK::ZAxis, kGravity};
  detail::ArmBodies bodies_;
};

void check_task(const std::string& where, const ArmTask& task, const planner::RobotModel& robot) {
  task.trajectory.validate(where);
  std::vector<std::string> names;
  for (const auto& j : robot.joints()) names.push_back(j.name);
  if (task.trajectory.joint_names != names) {
    std::string want, got;
    for (const auto& n : names) want += (want.empty() ? "" : ", ") + n;
    for (const auto& n : task.trajectory.joint_names) got += (got.empty() ? "" : ", ") + n;
    throw InputError(where + ": joint_names [" + got + "] are not the " + to_string(task.arm) + " arm's joints [" +
                     want + "]");
  }
  for (const auto& j : robot.joints())
    if (!(j.effort > 0) || !(j.velocity > 0))
      throw InputError(where + ": joint '" + j.name + "' of robot '" + robot.name() +
                       "' has no effort or velocity limit (URDF <limit effort velocity>); verification needs both");
}

}  // namespace

std::vector<FlangeLoad> task_loads(const planner::Arm& arm, const std::optional<HeldPart>& held,
                                   const planner::Assembly& assembly, double density) {
  std::vector<FlangeLoad> loads{{std::string(arm.gripper.name()) + " gripper", gripper_inertial(arm)}};
  if (held) {
    const planner::Part* part = assembly.find(held->id);
    if (!part) throw InputError("held part '" + held->id + "' is not a part of assembly " + assembly.dir.string());
    const Eigen::Isometry3d flange_from_part = arm.gripper_pose(Eigen::Isometry3d::Identity()) * held->in_gripper;
    planner::Inertial inertial;
    try {
      inertial = solid_inertial(part->mesh, density).transformed(flange_from_part);
    } catch (const InputError& e) {
      throw InputError("held part '" + held->id + "': " + e.what());
    }
    loads.push_back({"part " + held->id, inertial});
  }
  return loads;
}

TaskReport verify_task(std::size_t index, const ArmTask& task, const planner::Workcell& workcell,
                       const planner::Assembly& assembly, const TrackingOptions& options, const SceneCheck* scene,
                       const planner::CancelToken& cancel) {
  const std::string where = "task " + std::to_string(index) + " (" + to_string(task.arm) + " arm, " + task.kind + ")";
  const planner::Arm& arm = workcell.arm(task.arm);
  const planner::RobotModel& robot = *arm.robot;
  check_task(where, task, robot);
  if (!(options.step > 0) || !(options.sample_interval >= options.step))
    throw InputError("tracking options: need 0 < step ≤ sample_interval, got step " + std::to_string(options.step) +
                     " s, sample_interval " + std::to_string(options.sample_interval) + " s");

  const JointTrajectory& traj = task.trajectory;
  const std::vector<FlangeLoad> loads = task_loads(arm, task.held, assembly, options.density);
  TrackingSystem sys(arm, loads, traj, options);
  SimTK::State state = sys.system().getDefaultState();
  state.setTime(traj.times.front());
  for (std::size_t k = 0; k < sys.pins().size(); ++k) {
    sys.pins()[k].setOneQ(state, 0, traj.positions.front()[static_cast<Eigen::Index>(k)]);
    sys.pins()[k].setOneU(state, 0, traj.velocities.front()[static_cast<Eigen::Index>(k)]);
  }

  TaskReport r;
  r.index = index;
  r.arm = to_string(task.arm);
  r.kind = task.kind;
  r.duration = traj.duration();
  for (const auto& l : loads) r.payload_kg += l.inertial.mass;
  const int n = robot.dof();
  Eigen::VectorXd q_ref(n), v_ref(n), a_ref(n), q(n), u(n);
  auto measure = [&](const SimTK::State& s) {
    sys.system().realize(s, SimTK::Stage::Velocity);
    const double t = s.getTime() - traj.times.front();
    sys.reference().at(s.getTime(), q_ref, v_ref, a_ref);
    for (int k = 0; k < n; ++k) {
      q[k] = sys.pins()[static_cast<std::size_t>(k)].getOneQ(s, 0);
      u[k] = sys.pins()[static_cast<std::size_t>(k)].getOneU(s, 0);
    }
    const Eigen::VectorXd tau = sys.commanded(s);
    for (int k = 0; k < n; ++k) {
      const planner::ChainJoint& j = robot.joints()[static_cast<std::size_t>(k)];
      const double e = std::abs(q[k] - q_ref[k]), tr = std::abs(tau[k]) / j.effort, vr = std::abs(u[k]) / j.velocity;
      if (e > r.max_tracking_error) r.max_tracking_error = e, r.tracking_joint = k, r.tracking_time = t;
      if (tr > r.max_torque_ratio) r.max_torque_ratio = tr, r.torque_joint = k, r.torque_time = t;
      if (vr > r.max_velocity_ratio) r.max_velocity_ratio = vr, r.velocity_joint = k, r.velocity_time = t;
    }
    if (scene) {
      ++r.scene_checked;
      if (const planner::SceneContact c = scene->contact(index, t, q)) {
        if (r.contacts_outside_windows++ == 0) r.first_contact = c.first + " and " + c.second, r.first_contact_time = t;
      }
    }
    ++r.samples;
  };

  SimTK::RungeKuttaMersonIntegrator integrator(sys.system());
  integrator.setFixedStepSize(options.step);
  integrator.initialize(state);
  measure(integrator.getState());
  // Sample times on a fixed grid from the start, the last one exactly at the end.
  const double t0 = traj.times.front(), t1 = traj.times.back();
  const auto intervals = static_cast<std::size_t>(std::ceil((t1 - t0) / options.sample_interval - 1e-9));
  for (std::size_t i = 1; i <= intervals; ++i) {
    cancel.throw_if_cancelled();
    const double t = i == intervals ? t1 : t0 + static_cast<double>(i) * options.sample_interval;
    // The first call after initialize() only reports the start of the interval; later calls reach t.
    while (integrator.getTime() < t) integrator.stepTo(t);
    measure(integrator.getState());
  }

  std::vector<std::string> failed;
  auto joint = [&](int k) { return k < 0 ? std::string("-") : robot.joints()[static_cast<std::size_t>(k)].name; };
  if (!(r.max_tracking_error <= options.tolerance))
    failed.push_back(format("tracking: error %.3g rad on %s at t = %.3f s (tolerance %.3g rad)", r.max_tracking_error,
                            joint(r.tracking_joint).c_str(), r.tracking_time, options.tolerance));
  if (!(r.max_torque_ratio <= 1.0))
    failed.push_back(format("torque: %s needs %.3g x its %.4g N·m limit at t = %.3f s", joint(r.torque_joint).c_str(),
                            r.max_torque_ratio, robot.joints()[static_cast<std::size_t>(r.torque_joint)].effort,
                            r.torque_time));
  if (!(r.max_velocity_ratio <= 1.0))
    failed.push_back(format("velocity: %s reaches %.3g x its %.4g rad/s limit at t = %.3f s",
                            joint(r.velocity_joint).c_str(), r.max_velocity_ratio,
                            robot.joints()[static_cast<std::size_t>(r.velocity_joint)].velocity, r.velocity_time));
  if (r.contacts_outside_windows > 0)
    failed.push_back(format("collision: %s at t = %.3f s (%zu of %zu simulated configurations in contact)",
                            r.first_contact.c_str(), r.first_contact_time, r.contacts_outside_windows,
                            r.scene_checked));
  for (const auto& f : failed) r.reason += (r.reason.empty() ? "" : "; ") + f;
  r.pass = failed.empty();
  return r;
}

std::vector<TaskReport> verify_tasks(const std::vector<ArmTask>& tasks, const planner::Workcell& workcell,
                                     const planner::Assembly& assembly, const TrackingOptions& options,
                                     const SceneCheck* scene, planner::Executor& executor,
                                     const planner::CancelToken& cancel) {
  std::vector<TaskReport> out(tasks.size());
  executor.parallel_for(tasks.size(), [&](std::size_t i) {
    out[i] = verify_task(i, tasks[i], workcell, assembly, options, scene, cancel);
  });
  return out;
}

}  // namespace tandem::sim
