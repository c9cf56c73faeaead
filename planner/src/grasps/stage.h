#pragma once
// Internals of the grasp stage shared by its translation units: the scene every check reads, candidates, and the
// per-candidate result.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "bodies.h"
#include "tandem/planner/geometry.h"
#include "tandem/planner/grasps.h"

namespace tandem::planner::grasps {

/// One part in the grasp scene (world frame = assembly frame + assembly centre, metres).
struct ScenePart {
  const Part* part = nullptr;
  Aabb box;                                 ///< world box at the assembled pose
  std::vector<Eigen::Vector3d> timesteps;   ///< world translations from the assembled pose (base part: {0})
  std::vector<bool> after;                  ///< after[j]: part j is still present when this part is removed
};

/// Everything the checks read; built once, shared read-only by the workers.
struct Scene {
  const Workcell* workcell = nullptr;
  GraspOptions options;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::vector<ScenePart> parts;
  double ground_top = 0.0;  ///< grasp-generation ground: the table top plus its safety margin
  Aabb keepout;
  std::array<ArmBodies, 2> arms;
  Aabb part_box(int i, const Eigen::Vector3d& offset) const {
    Aabb b = parts[i].box;
    b.min += offset;
    b.max += offset;
    return b;
  }
};

/// A gripper pose on a part before feasibility (world frame at the assembled pose).
struct Candidate {
  int id = 0;
  double ratio = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> contacts;
};

/// Antipodal pairs and gripper candidates of part `index`, with the counts of pairs dropped for width/contact.
struct CandidateSet {
  std::uint64_t pairs = 0;
  std::uint64_t generated = 0;  ///< gripper poses made (before the contact test)
  std::vector<Candidate> candidates;
  std::map<std::string, std::uint64_t> rejected;  ///< "no antipodal pair", "width", "contact"
};
/// Candidate ids start at `first_id`.
CandidateSet make_candidates(const Scene& scene, int index, std::uint64_t seed, int first_id);

/// Move and hold results of one candidate: a grasp, or the name of the check that rejected it.
struct Outcome {
  std::optional<Grasp> move, hold;
  std::string move_reason, hold_reason;
};

/// Checks candidates of one part with its own IK solvers (one per worker task).
class Checker {
 public:
  Checker(const Scene& scene, int part);
  Outcome check(const Candidate& c, std::uint64_t seed);
  /// Adds to `grasp.hold_move` the parts whose motion (middle and end samples) the hold gripper or arm would hit.
  void add_motion_conflicts(Grasp& grasp);
  Tally tally;

 private:
  const Scene& scene_;
  int part_;
  IkSolver move_ik_, hold_ik_;
};

/// The rigid bodies of one grasp at one timestep in the world, for arm–arm tests.
struct Rig {
  std::vector<std::shared_ptr<const ConvexBody>> own;  ///< gripper bodies the placed pieces point to
  std::vector<Placed> placed;
  Aabb box;
};
/// Move side: buffered gripper at r and r + 0.1 and the buffered arm; hold side: the same unbuffered.
std::vector<Rig> grasp_rigs(const Scene& scene, ArmRole role, const Grasp& grasp);
/// True when no body of `m` touches a body of `h`.
bool rigs_apart(const Rig& m, const Rig& h, Tally& tally);

/// Opening used for collision checks: a margin more open than the grasp, within the gripper's range.
inline double check_ratio(const Gripper& g, double r, double margin) { return std::min(r + margin, g.max_ratio()); }

}  // namespace tandem::planner::grasps
