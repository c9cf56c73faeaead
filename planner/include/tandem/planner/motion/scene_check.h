#pragma once
// The motion stage's collision scene rebuilt from a motion result, for configurations an arm actually reaches (the
// verify stage's simulated ones, not the planned ones).
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/robot/workcell.h"

namespace tandem::planner {

/// An undeclared contact found by TaskScenes: the two bodies, named for an engineer ("move arm link panda_link5",
/// "part '3'", "fixture", "table", "hold gripper finger", "held part '2'").
struct SceneContact {
  std::string first, second;
  explicit operator bool() const { return !first.empty(); }
};

/// The scene of every arm motion of a motion result as the motion stage saw it at the task's start: the moving arm
/// with its gripper and held part, the other arm where it stands, the placed and waiting parts at their poses, the
/// fixture and the table; real meshes, no collision buffers (the motion stage's unbuffered checks). Outside the
/// task's contact windows nothing may touch; inside one the held part may touch only the bodies the window lists.
class TaskScenes {
 public:
  /// Throws InputError when the motion result names parts not in `assembly` or a part has no pickup pose.
  TaskScenes(const Assembly& assembly, const Workcell& workcell, const PickupScene& pickup, const MotionResult& motion,
             const MotionOptions& options, Executor& executor);
  ~TaskScenes();
  TaskScenes(const TaskScenes&) = delete;
  TaskScenes& operator=(const TaskScenes&) = delete;

  /// The first contact the task's windows do not allow with task `task`'s arm at joint configuration q (rad), t
  /// seconds into the task; empty when there is none. Safe to call concurrently for different tasks, not for one.
  /// Throws InputError when `task` is not an arm motion or q has the wrong size.
  SceneContact contact(std::size_t task, double t, const Eigen::VectorXd& q) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tandem::planner
