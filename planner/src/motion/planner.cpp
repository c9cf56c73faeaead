// The motion stage: scene, script (serial, cheap), then every arm task in parallel — its free middle planned by
// RRT-Connect, the whole path timed and re-checked densely as timed — and the results merged by task index, so the
// output does not depend on the worker count.
#include <algorithm>
#include <cmath>
#include <mutex>

#include "stage.h"
#include "tandem/planner/error.h"
#include "tandem/planner/format.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/random.h"

namespace tandem::planner {
namespace {

using motion::ArmPlan;
using motion::Checker;
using motion::World;

const char* kPlaceNames[] = {"fixture", "assembled", "held"};
const char* kKindNames[] = {"transit", "transfer", "insert", "retract", "switch", "handover", "gripper"};

std::string joints_text(const Eigen::VectorXd& q) {
  if (q.size() == 0) return "(a pose)";
  std::string s = "[";
  for (Eigen::Index k = 0; k < q.size(); ++k) s += format("%s%.4f", k ? ", " : "", q[k]);
  return s + "]";
}

std::string describe(const MotionFailure& f) {
  // Steps are counted from 1 in messages, as the printed plan numbers them; files keep the 0-based index.
  std::string s = "step " + std::to_string(f.step + 1) + ", " + to_string(f.arm) + " arm, " + to_string(f.kind);
  if (!f.part.empty()) s += " of part " + f.part;
  return s + ": " + f.reason + "; start " + joints_text(f.start) + ", goal " + joints_text(f.goal);
}

// Speed caps per segment of a Cartesian stretch: `speed` m/s of the gripper origin, as joint-space path speed.
void cartesian_caps(const Arm& arm, const std::vector<Eigen::VectorXd>& q, double speed, std::vector<double>& caps) {
  for (std::size_t i = 0; i + 1 < q.size(); ++i) {
    const double dq = (q[i + 1] - q[i]).norm();
    const double dp = (arm.gripper_pose_at(q[i + 1]).translation() - arm.gripper_pose_at(q[i]).translation()).norm();
    caps.push_back(dp > 1e-9 && dq > 0 ? speed * dq / dp : std::numeric_limits<double>::infinity());
  }
}

struct Planned {
  TimedSamples trajectory;
  double trapezoid_s = 0.0;
  std::vector<ContactWindow> windows;
  std::optional<std::string> error;
  std::uint64_t seed = 0;
  bool queried = false;
  double seconds = 0.0;
  MotionCounters counters;
};

// The stretch of a task in which the held part may touch the window's bodies.
std::vector<ContactWindow> windows_of(const ArmPlan& plan, const Arm& arm, const TimedSamples& t) {
  if (plan.window_with.empty() || t.times.empty()) return {};
  if (plan.whole_window) return {{0.0, t.duration(), plan.window_with}};
  if (plan.lift_window_m <= 0) return {};
  const Eigen::Vector3d p0 = arm.gripper_pose_at(t.positions.front()).translation();
  std::size_t m = 0;
  while (m + 1 < t.times.size() &&
         (arm.gripper_pose_at(t.positions[m]).translation() - p0).norm() <= plan.lift_window_m)
    ++m;
  return {{0.0, t.times[m], plan.window_with}};
}

// The timed trajectory re-checked at the check step, unbuffered, contacts allowed inside the windows.
std::string verify(Checker& c, const TimedSamples& t, const std::vector<ContactWindow>& windows, double step) {
  auto allowed = [&](double time) {
    for (const auto& w : windows)
      if (time >= w.from_s - 1e-12 && time <= w.to_s + 1e-12) return true;
    return false;
  };
  for (std::size_t m = 0; m < t.times.size(); ++m) {
    const int sub = m == 0 ? 1
                           : std::max(1, static_cast<int>(std::ceil(
                                             (t.positions[m] - t.positions[m - 1]).cwiseAbs().maxCoeff() / step)));
    for (int j = 1; j <= sub; ++j) {
      const double f = static_cast<double>(j) / sub;
      const Eigen::VectorXd q =
          m == 0 ? t.positions[0] : t.positions[m - 1] + f * (t.positions[m] - t.positions[m - 1]);
      const double time = m == 0 ? 0.0 : t.times[m - 1] + f * (t.times[m] - t.times[m - 1]);
      if (const auto h = c.check(q, false, {allowed(time)}))
        return c.describe(h) + " at " + std::to_string(time) + " s";
    }
  }
  return "";
}

Planned plan_task(const World& world, const ArmPlan& plan, std::uint64_t seed, const CancelToken& cancel) {
  Planned out;
  const MotionOptions& o = world.options;
  Checker c(world, plan.frozen);
  const Arm& arm = c.arm();
  JointPath path;
  path.waypoints = plan.head;
  cartesian_caps(arm, plan.head, plan.head_speed_m_s, path.speed_cap);
  if (plan.free) {
    out.seed = seed;
    const motion::FreeMotion m =
        motion::plan_free(c, plan.buffered, plan.head.back(), plan.tail.front(), seed, o, cancel);
    out.queried = m.queried;
    out.seconds = m.seconds;
    if (!m.solved) {
      out.error = m.reason;
      out.counters.validity_checks = c.checks;
      return out;
    }
    for (std::size_t i = 1; i < m.path.size(); ++i) {
      path.waypoints.push_back(m.path[i]);
      path.speed_cap.push_back(std::numeric_limits<double>::infinity());
    }
    const std::size_t tail_start = path.waypoints.size() - 1;
    for (std::size_t i = 1; i < plan.tail.size(); ++i) path.waypoints.push_back(plan.tail[i]);
    std::vector<Eigen::VectorXd> tail(path.waypoints.begin() + static_cast<long>(tail_start), path.waypoints.end());
    cartesian_caps(arm, tail, plan.tail_speed_m_s, path.speed_cap);
  }
  const KinematicLimits& limits = world.limits[static_cast<int>(plan.frozen.arm)];
  // Blends cut corners of the checked polyline: when the timed path collides, blend less, and at last not at all.
  TimingOptions timing = o.timing;
  std::string why;
  for (int attempt = 0; attempt < 4; ++attempt) {
    if (attempt == 3) timing.max_deviation = 0.0;
    out.trajectory = time_optimal(path, limits, timing);
    out.windows = windows_of(plan, arm, out.trajectory);
    why = verify(c, out.trajectory, out.windows, o.check_step_rad);
    if (why.empty()) break;
    timing.max_deviation /= 4.0;
  }
  if (!why.empty()) out.error = "the timed trajectory collides: " + why;
  out.trapezoid_s = trapezoid(path, limits, timing).duration();
  out.counters.validity_checks = c.checks;
  out.counters.collision_queries = c.tally.collision_queries;
  return out;
}

}  // namespace

const char* to_string(TaskKind kind) { return kKindNames[static_cast<int>(kind)]; }
const char* to_string(PartPlace place) { return kPlaceNames[static_cast<int>(place)]; }

MotionResult plan_motion(const Assembly& assembly, const PrecedenceResult& precedence, const GraspResult& grasps,
                         const SequenceResult& sequence, const Workcell& workcell, const PickupScene& pickup,
                         const MotionOptions& options, Executor& executor, const CancelToken& cancel,
                         ProgressSink& progress) {
  if (sequence.status != Status::Succeeded)
    throw InputError(std::string("motion: the sequence stage did not succeed (") + to_string(sequence.status) +
                     "): nothing to plan");
  progress.progress("motion", 0.0, "building the collision scene");
  const World world = motion::make_world(assembly, workcell, pickup, options, executor);
  cancel.throw_if_cancelled();
  progress.progress("motion", 0.05, "building the command script");
  motion::Script script = motion::build_script(world, precedence, grasps, sequence, cancel);
  MotionResult result;
  result.workcell = workcell.name;
  result.sample_rate_hz = options.timing.sample_rate_hz;
  result.counters = script.counters;
  if (script.failure) {
    result.status = Status::Failed;
    result.failure = script.failure;
    result.message = describe(*script.failure);
    return result;
  }

  const std::size_t n = script.plans.size();
  std::vector<Planned> planned(n);
  std::mutex progress_mutex;
  std::size_t done = 0;
  progress.progress("motion", 0.1, "planning " + std::to_string(n) + " arm motions");
  executor.parallel_for(n, [&](std::size_t i) {
    cancel.throw_if_cancelled();
    const ArmPlan& plan = script.plans[i];
    const std::uint64_t seed =
        SplitMix(options.seed ^ stable_hash("motion/task/" + std::to_string(plan.task))).next() | 1u;
    planned[i] = plan_task(world, plan, seed, cancel);
    // Sinks need not be thread-safe: reports are serialised here.
    const std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    progress.progress("motion", 0.1 + 0.9 * static_cast<double>(done) / n,
                      "planned " + std::to_string(done) + " of " + std::to_string(n) + " arm motions");
  });
  cancel.throw_if_cancelled();

  for (std::size_t i = 0; i < n; ++i) {
    const Planned& p = planned[i];
    MotionTask& task = script.tasks[script.plans[i].task];
    result.counters.validity_checks += p.counters.validity_checks;
    result.counters.collision_queries += p.counters.collision_queries;
    if (p.queried) {
      ++result.counters.queries;
      result.query_seconds.push_back(p.seconds);
    }
    if (p.error && !result.failure) {
      MotionFailure f;
      f.step = task.step;
      f.arm = task.arm;
      f.kind = task.kind;
      f.part = task.part;
      f.start = script.plans[i].head.front();
      f.goal = script.plans[i].goal();
      f.reason = *p.error;
      result.failure = f;
    }
    task.trajectory = p.trajectory;
    task.contacts = p.windows;
    task.seed = p.seed;
    task.duration_s = p.trajectory.duration();
    task.trapezoid_duration_s = p.trapezoid_s;
  }
  if (result.failure) {
    result.status = Status::Failed;
    result.message = describe(*result.failure);
    return result;
  }
  double t = 0.0, trap = 0.0;
  for (MotionTask& task : script.tasks) {
    if (task.kind == TaskKind::Gripper) {
      const double d = std::abs(task.width_to_m - task.width_from_m) / options.gripper_speed_m_s;
      task.duration_s = task.trapezoid_duration_s = d;
    }
    task.start_s = t;
    t += task.duration_s;
    trap += task.trapezoid_duration_s;
  }
  result.duration_s = t;
  result.trapezoid_duration_s = trap;
  result.tasks = std::move(script.tasks);
  progress.progress("motion", 1.0, "done");
  return result;
}

}  // namespace tandem::planner
