// The motion scene of each task rebuilt from motion.json: the same World and Checker the motion stage plans with,
// frozen from the task's recorded start (both arms, every part's placement), asked unbuffered.
#include "tandem/planner/motion/scene_check.h"

#include <optional>

#include "scene.h"
#include "tandem/planner/error.h"

namespace tandem::planner {

using motion::Checker;
using motion::Frozen;

struct TaskScenes::Impl {
  motion::World world;
  const MotionResult* motion = nullptr;
  std::vector<std::optional<Checker>> checkers;  ///< per task of motion.json; empty for gripper commands
};

namespace {

Frozen frozen_of(const motion::World& w, const MotionTask& t, std::size_t index) {
  auto part_index = [&](const std::string& id) {
    const int i = w.index(id);
    if (i < 0)
      throw InputError("motion.json: task " + std::to_string(index) + " names part '" + id +
                       "', which is not in the assembly");
    return i;
  };
  Frozen f;
  f.arm = t.arm;
  const ArmRole other = motion::other_arm(t.arm);
  const ArmState& s = t.start[static_cast<int>(t.arm)];
  f.opening = s.opening;
  if (s.held) {
    f.held = part_index(s.held->part);
    f.held_in_gripper = s.held->in_gripper.isometry();
  }
  for (const PartPlacement& p : t.parts) {
    const int i = part_index(p.part);
    if (i != f.held) f.still.emplace_back(i, p.pose.isometry());
  }
  f.other_q = t.start[static_cast<int>(other)].q;
  f.other_opening = t.start[static_cast<int>(other)].opening;
  return f;
}

}  // namespace

TaskScenes::TaskScenes(const Assembly& assembly, const Workcell& workcell, const PickupScene& pickup,
                       const MotionResult& motion, const MotionOptions& options, Executor& executor)
    : impl_(std::make_unique<Impl>()) {
  impl_->world = motion::make_world(assembly, workcell, pickup, options, executor, false);
  impl_->motion = &motion;
  impl_->checkers.resize(motion.tasks.size());
  for (std::size_t i = 0; i < motion.tasks.size(); ++i) {
    const MotionTask& t = motion.tasks[i];
    if (t.kind == TaskKind::Gripper || t.trajectory.times.empty()) continue;
    impl_->checkers[i].emplace(impl_->world, frozen_of(impl_->world, t, i));
  }
}

TaskScenes::~TaskScenes() = default;

SceneContact TaskScenes::contact(std::size_t task, double t, const Eigen::VectorXd& q) const {
  if (task >= impl_->checkers.size() || !impl_->checkers[task])
    throw InputError("scene check: task " + std::to_string(task) + " is not an arm motion of motion.json");
  Checker& c = *impl_->checkers[task];
  if (q.size() != c.arm().robot->dof())
    throw InputError("scene check: task " + std::to_string(task) + ": " + std::to_string(q.size()) +
                     " joint values for the " + std::to_string(c.arm().robot->dof()) + " joints of " +
                     c.arm().robot->name());
  const MotionTask& m = impl_->motion->tasks[task];
  const ContactWindow* window = nullptr;
  for (const ContactWindow& w : m.contacts)
    if (t >= w.from_s - 1e-9 && t <= w.to_s + 1e-9) window = &w;
  motion::Allow allow;
  allow.held_contacts = window != nullptr;
  if (const motion::Hit h = c.check(q, false, allow)) return c.bodies(h);
  if (!window) return {};
  // Only the bodies the window does not list are tested: the listed ones are where an insertion slides.
  const std::vector<std::string> other = c.held_contacts(q, window->with);
  if (other.empty()) return {};
  const std::string& body = other.front();
  return {"held part '" + m.start[static_cast<int>(m.arm)].held->part + "'",
          body == "table" || body == "fixture" ? body : "part '" + body + "'"};
}

}  // namespace tandem::planner
