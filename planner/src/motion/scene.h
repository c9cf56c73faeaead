#pragma once
// Internals of the motion stage: the collision scene of SPEC 7.2 and the configuration check every motion uses.
#include <fcl/geometry/shape/box.h>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tandem/planner/collision/bodies.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/motion/scene_check.h"

namespace tandem::planner::motion {
// The motion checks are written in terms of the shared collision bodies.
using namespace collision;

/// A mesh of the scene: its BVH as it is and buffered, with the bounding box of each in the mesh's own frame.
struct SceneMesh {
  std::shared_ptr<const Bvh> plain, buffered;
  Aabb box, buffered_box;
  std::vector<Eigen::Vector3d> hull;  ///< convex hull vertices: the tight world box of the mesh moved anywhere
};

/// What the checks read that stays fixed for the job; built once, shared read-only by the workers. World frame,
/// metres.
struct World {
  const Workcell* workcell = nullptr;
  MotionOptions options;
  std::vector<std::string> ids;      ///< part ids in the assembly's order (sorted)
  std::vector<SceneMesh> parts;      ///< assembly frame; buffered by the still-part buffer
  std::optional<SceneMesh> fixture;  ///< world frame; buffered like the parts
  std::array<ArmBodies, 2> arms;
  Eigen::Isometry3d assembled = Eigen::Isometry3d::Identity();  ///< every part's world transform when assembled
  std::vector<Eigen::Isometry3d> pickup;                        ///< each part's world transform on the fixture
  std::shared_ptr<const fcl::Boxd> ground;                      ///< a slab placed with its top face at a ground height
  double arm_ground = 0.0;                 ///< arm and gripper boxes below this height touch the table
  double part_ground_plain = 0.0;          ///< a held part below this height touches the table
  double part_ground_buffered = 0.0;       ///< the same with the motion-planning ground buffer
  std::array<KinematicLimits, 2> limits;   ///< per arm, scaled
  int index(const std::string& id) const;  ///< −1 when absent
};

/// The arm that is not `role`.
inline ArmRole other_arm(ArmRole role) { return role == ArmRole::Move ? ArmRole::Hold : ArmRole::Move; }

/// Builds the world; throws InputError when a part has no pickup pose. Without buffers the buffered meshes are the
/// plain ones (for unbuffered checks only).
World make_world(const Assembly& assembly, const Workcell& workcell, const PickupScene& pickup,
                 const MotionOptions& options, Executor& executor, bool with_buffers = true);

/// The frozen world of one motion: the moving arm's opening and held part, the world pose of every other part, the
/// other arm where it stands.
struct Frozen {
  ArmRole arm = ArmRole::Move;
  double opening = kOpenRatioRest;
  int held = -1;  ///< part index, −1 when the arm holds nothing
  Eigen::Isometry3d held_in_gripper = Eigen::Isometry3d::Identity();
  std::vector<std::pair<int, Eigen::Isometry3d>> still;  ///< part index, world pose (the other arm's part included)
  Eigen::VectorXd other_q;
  double other_opening = kOpenRatioRest;
};

/// What a check may let pass.
struct Allow {
  bool held_contacts = false;  ///< the held part touching still parts, the fixture or the table (insertion, lift-off)
  bool held_ground = false;    ///< the held part within the buffered ground margin (walks that end with a lift)
};

/// The first collision a check found: what, the part involved (−1: none) and the moving arm's or gripper's piece
/// (index into its bodies; −1: not known).
struct Hit {
  const char* what = nullptr;
  int part = -1;
  int piece = -1;
  explicit operator bool() const { return what != nullptr; }
};

/// The configuration check of SPEC 7.2 for one motion: arm, gripper and held part against the table, the
/// workspace shell, the still parts, the fixture and the other arm, plus self-collision and arm vs own gripper.
/// Buffered: arms and grippers grown by their buffers, still parts and fixture by theirs, the held part checked
/// against the ground buffer. Not thread-safe: one per worker task.
class Checker {
 public:
  Checker(const World& world, const Frozen& frozen);
  Hit check(const JointRef& q, bool buffered, Allow allow = {});
  bool valid(const JointRef& q, bool buffered, Allow allow = {}) { return !check(q, buffered, allow); }
  /// "arm-part 3", "held-fixture", ... for a hit.
  std::string describe(const Hit& hit) const;
  /// The two bodies of a hit, named for an engineer ("move arm link panda_link5", "part '3'").
  SceneContact bodies(const Hit& hit) const;
  /// The bodies the held part touches at q (unbuffered): part ids, "fixture", "table"; those in `skip` are not
  /// tested.
  std::vector<std::string> held_contacts(const JointRef& q, const std::vector<std::string>& skip = {});
  const Arm& arm() const { return arm_; }
  const Frozen& frozen() const { return frozen_; }
  /// Gripper pose at q.
  Eigen::Isometry3d gripper_pose(const JointRef& q) const { return arm_.gripper_pose_at(q); }

  Tally tally;
  std::uint64_t checks = 0;

 private:
  struct Still {
    int part;
    Eigen::Isometry3d pose;
    Aabb box, buffered_box;
  };
  bool held_on_ground(const Eigen::Isometry3d& pose, const Aabb& box, double top);

  const World& world_;
  Frozen frozen_;
  const Arm& arm_;
  const ArmBodies& bodies_;
  GripperBodies gripper_, other_gripper_, other_gripper_vs_parts_;
  std::vector<Placed> other_plain_, other_buffered_;
  Aabb other_plain_box_, other_buffered_box_;
  /// The other arm as this arm's held part meets it: its gripper opened by MotionOptions::closed_slack_ratio.
  std::vector<Placed> other_vs_part_plain_, other_vs_part_buffered_;
  std::vector<Still> still_;
  Aabb fixture_box_, fixture_buffered_box_;
  ChainPoses poses_;
};

}  // namespace tandem::planner::motion
