// Dual-arm pair filtering (SPEC 3.7): the move side buffered, the hold side as it is, at every move timestep.
#include "stage.h"

namespace tandem::planner::grasps {

std::vector<Rig> grasp_rigs(const Scene& scene, ArmRole role, const Grasp& grasp) {
  const Arm& arm = scene.workcell->arm(role);
  const ArmBodies& ab = scene.arms[static_cast<int>(role)];
  const bool buffered = role == ArmRole::Move;
  std::vector<Rig> rigs;
  const double margin = scene.options.ratio_margin;
  const double ratios[2] = {check_ratio(arm.gripper, grasp.ratio, margin),
                            check_ratio(arm.gripper, retract_ratio(arm.gripper, grasp.ratio), margin)};
  std::vector<std::shared_ptr<const ConvexBody>> own;
  for (double r : ratios) {
    auto g = gripper_bodies(arm.gripper, r, scene.workcell->buffers);
    for (auto& b : buffered ? g.buffered : g.plain) own.push_back(std::make_shared<const ConvexBody>(std::move(b)));
  }
  for (std::size_t t = 0; t < grasp.poses.size(); ++t) {
    Rig rig;
    rig.own = own;
    for (const auto& b : own) rig.placed.push_back(place(*b, grasp.poses[t]));
    for (const auto& l : place_arm(arm, buffered ? ab.buffered : ab.plain, ab.link, grasp.q[t])) rig.placed.push_back(l);
    rig.box = union_box(rig.placed);
    rigs.push_back(std::move(rig));
  }
  return rigs;
}

bool rigs_apart(const Rig& m, const Rig& h, Tally& tally) {
  if (!m.box.overlaps(h.box)) return true;
  for (const auto& a : m.placed) {
    if (!a.box.overlaps(h.box)) continue;
    for (const auto& b : h.placed)
      if (touches(a, b, tally)) return false;
  }
  return true;
}

}  // namespace tandem::planner::grasps
