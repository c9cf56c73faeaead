// Feasibility of one candidate (SPEC 3.5): gripper checks at every timestep first (no IK needed), then IK and arm
// checks, then the retract pose. Each result stops at its first rejecting check, whose name is its reason.
#include <algorithm>

#include "../precedence/random.h"
#include "stage.h"

namespace tandem::planner::grasps {
namespace {

IkOptions grasp_ik_options() {
  IkOptions o;
  // Most grasp targets are either reached from the seed or not at all: a few random restarts find the rest, and a
  // joint-limit diagnosis (an unbounded re-solve) is of no use here.
  o.random_restarts = 6;
  o.diagnose_joint_limits = false;
  return o;
}

Eigen::Isometry3d translated(const Eigen::Isometry3d& pose, const Eigen::Vector3d& t) {
  Eigen::Isometry3d out = pose;
  out.translation() += t;
  return out;
}

// Parts touched by a set of bodies, the grasped part at `own_offset`, the others assembled. Returns the reason
// ("…-part" for the grasped part, "…-blocking" for a part still present) or "" with `hits` marked.
std::string part_contacts(const Scene& s, int part, const std::vector<Placed>& bodies,
                          const Eigen::Vector3d& own_offset, const std::string& what, std::vector<char>& hits,
                          Tally& tally, bool test_own) {
  const Aabb all = union_box(bodies);
  for (std::size_t j = 0; j < s.parts.size(); ++j) {
    const bool own = static_cast<int>(j) == part;
    if (own && !test_own) continue;
    const Eigen::Vector3d offset = own ? own_offset : Eigen::Vector3d::Zero();
    const Aabb box = s.part_box(static_cast<int>(j), offset);
    if (!all.overlaps(box) || (!own && hits[j] && !s.parts[part].after[j])) continue;
    for (const auto& b : bodies)
      if (touches_part(b, *s.parts[j].part->bvh, s.centre + offset, box, tally)) {
        if (own) return what + "-part";
        if (s.parts[part].after[j]) return what + "-blocking";
        hits[j] = 1;
        break;
      }
  }
  return "";
}

bool any_touches_box(const std::vector<Placed>& bodies, const Aabb& box) {
  return std::any_of(bodies.begin(), bodies.end(), [&](const Placed& p) { return touches_box(p, box); });
}

bool below(const std::vector<Placed>& bodies, double z) {
  return std::any_of(bodies.begin(), bodies.end(), [&](const Placed& p) { return p.box.min.z() < z; });
}

std::vector<std::string> names(const Scene& s, const std::vector<char>& hits) {
  std::vector<std::string> out;
  for (std::size_t j = 0; j < hits.size(); ++j)
    if (hits[j]) out.push_back(s.parts[j].part->id);
  return out;
}

}  // namespace

Checker::Checker(const Scene& scene, int part)
    : scene_(scene),
      part_(part),
      move_ik_(scene.workcell->move().make_ik(scene.workcell->move().grasp_limits, grasp_ik_options())),
      hold_ik_(scene.workcell->hold().make_ik(scene.workcell->hold().grasp_limits, grasp_ik_options())) {}

Outcome Checker::check(const Candidate& c, std::uint64_t seed) {
  const Scene& s = scene_;
  const Workcell& wc = *s.workcell;
  const GraspOptions& o = s.options;
  const ScenePart& sp = s.parts[part_];
  const std::size_t n = s.parts.size();
  Outcome out;
  std::vector<char> move_hits(n, 0), hold_hits(n, 0);
  const Gripper& gripper = wc.move().gripper;
  const double r_retract = retract_ratio(gripper, c.ratio);
  const GripperBodies at_grasp = gripper_bodies(gripper, check_ratio(gripper, c.ratio, o.ratio_margin), wc.buffers);
  const GripperBodies at_retract =
      gripper_bodies(gripper, check_ratio(gripper, r_retract, o.ratio_margin), wc.buffers);

  // Gripper checks: t = 0 decides both results (both openings), t > 0 the move result only.
  const std::size_t steps = sp.timesteps.size();
  for (std::size_t t = 0; t < steps && (t == 0 || out.move_reason.empty()); ++t) {
    const Eigen::Isometry3d pose = translated(c.pose, sp.timesteps[t]);
    for (const GripperBodies* g : {&at_grasp, &at_retract}) {
      if (t > 0 && g == &at_retract) break;
      std::string why;
      const auto buffered = place_all(g->buffered, pose);
      if (below(buffered, s.ground_top) || any_touches_box(buffered, s.keepout)) why = "gripper-ground";
      // The gripper moves rigidly with its part, so its own-part test at t > 0 repeats the one at t = 0.
      if (why.empty() && t == 0) {
        std::vector<char> none(n, 0);
        why = part_contacts(s, part_, place_all(g->plain, pose), Eigen::Vector3d::Zero(), "gripper", none, tally,
                            true);
      }
      if (why.empty()) why = part_contacts(s, part_, buffered, sp.timesteps[t], "gripper", move_hits, tally, false);
      if (why.empty()) continue;
      out.move_reason = why;
      if (t == 0) out.hold_reason = why;
      break;
    }
    if (t == 0 && out.hold_reason.empty()) hold_hits = move_hits;
  }

  // Arm checks at one pose: IK, obstacles, parts, self, gripper.
  auto arm_at = [&](ArmRole role, const Eigen::Isometry3d& pose, const Eigen::Vector3d& own_offset,
                    const Eigen::VectorXd& from, std::uint64_t rng, Eigen::VectorXd& q,
                    std::vector<char>& hits) -> std::string {
    const Arm& arm = wc.arm(role);
    const ArmBodies& ab = s.arms[static_cast<int>(role)];
    IkSolver& ik = role == ArmRole::Move ? move_ik_ : hold_ik_;
    ++tally.ik_calls;
    const IkResult r = ik.solve(arm.ee_pose(pose), from, rng);
    if (!r.solved()) return "ik";
    q = r.q;
    auto links = place_arm(arm, ab.buffered, ab.link, q);
    // The base link sits on the table and inside the workspace wall's corner: ignored (SPEC 1.3).
    links.erase(std::remove_if(links.begin(), links.end(), [&](const Placed& p) { return ab.joint[p.tag] < 0; }),
                links.end());
    Aabb inner = arm.workspace;
    inner.min.array() -= 0.001;
    if (below(links, s.ground_top) || any_touches_box(links, s.keepout) ||
        std::any_of(links.begin(), links.end(), [&](const Placed& p) {
          return (p.box.min.array() < inner.min.array()).any() || (p.box.max.array() > inner.max.array()).any();
        }))
      return "arm-ground";
    if (auto why = part_contacts(s, part_, links, own_offset, "arm", hits, tally, true); !why.empty()) return why;
    std::vector<const Placed*> by_piece(ab.buffered.size(), nullptr);
    for (const auto& p : links) by_piece[p.tag] = &p;
    for (const auto& [i, j] : ab.self_pairs)
      if (by_piece[i] && by_piece[j] && touches(*by_piece[i], *by_piece[j], tally)) return "arm-self";
    const auto grip = place_all(at_grasp.plain, pose);
    for (const auto& l : links) {
      if (!ab.gripper_check[l.tag]) continue;
      for (std::size_t k = 0; k < grip.size(); ++k)
        if (at_grasp.kinds[k] != PieceKind::Sensor && touches(l, grip[k], tally)) return "arm-gripper";
    }
    return "";
  };

  // Retract: step the opened, buffered gripper back along −z until it is clear of every assembled part, then IK.
  auto retract = [&](ArmRole role, const Eigen::VectorXd& q0, std::uint64_t rng, Grasp& g) -> bool {
    const Eigen::Vector3d back = -(c.pose.linear() * Eigen::Vector3d::UnitZ());
    for (int k = 1; k <= o.max_retract_steps; ++k) {
      const Eigen::Isometry3d pose = translated(c.pose, k * o.retract_step_m * back);
      const auto bodies = place_all(at_retract.buffered, pose);
      const Aabb all = union_box(bodies);
      bool clear = true;
      for (std::size_t j = 0; j < n && clear; ++j) {
        const Aabb box = s.part_box(static_cast<int>(j), Eigen::Vector3d::Zero());
        if (!all.overlaps(box)) continue;
        for (const auto& b : bodies)
          if (touches_part(b, *s.parts[j].part->bvh, s.centre, box, tally)) {
            clear = false;
            break;
          }
      }
      if (!clear) continue;
      const Arm& arm = wc.arm(role);
      ++tally.ik_calls;
      const IkResult r = (role == ArmRole::Move ? move_ik_ : hold_ik_).solve(arm.ee_pose(pose), q0, rng);
      if (!r.solved()) return false;
      g.retract = pose;
      g.q_retract = r.q;
      return true;
    }
    return false;
  };

  auto base_grasp = [&]() {
    Grasp g;
    g.id = c.id;
    g.ratio = c.ratio;
    g.contacts = c.contacts;
    return g;
  };

  // A 7-joint arm reaches most poses in many ways, and the first IK solution may sweep a link through an obstacle
  // another one avoids: after a collision (not after "ik" or "retract"), retry from random configurations. Only
  // t = 0 starts afresh; later timesteps follow from the previous one, so the move stays a small joint motion.
  // `attempt_once(start, rng)` returns its rejection reason ("" when it kept a grasp); the hits the gripper checks
  // found are restored before each attempt.
  const auto with_retries = [&](ArmRole role, std::uint64_t tag, std::vector<char>& hits, const auto& attempt_once) {
    const std::vector<char> gripper_hits = hits;
    const JointBounds& bounds = (role == ArmRole::Move ? move_ik_ : hold_ik_).bounds();
    std::string why;
    for (int attempt = 0; attempt <= o.collision_retries; ++attempt) {
      hits = gripper_hits;
      const std::uint64_t rng = seed ^ (tag + 0x10000 * static_cast<std::uint64_t>(attempt));
      precedence::SplitMix r(rng ^ 7);
      const Eigen::VectorXd start = attempt == 0 ? wc.arm(role).rest : uniform_in(bounds, [&] { return r.uniform(); });
      why = attempt_once(start, rng);
      if (why.empty() || why == "ik" || why == "retract") break;
    }
    return why;
  };

  if (out.hold_reason.empty())
    out.hold_reason =
        with_retries(ArmRole::Hold, 0x1001, hold_hits, [&](const Eigen::VectorXd& start, std::uint64_t rng) {
          Grasp g = base_grasp();
          Eigen::VectorXd q;
          std::string why = arm_at(ArmRole::Hold, c.pose, Eigen::Vector3d::Zero(), start, rng, q, hold_hits);
          if (why.empty() && !retract(ArmRole::Hold, q, rng ^ 0x3, g)) why = "retract";
          if (why.empty()) {
            g.poses = {c.pose};
            g.q = {q};
            g.hold_fix = names(s, hold_hits);
            g.hold_move = g.hold_fix;
            out.hold = std::move(g);
          }
          return why;
        });
  if (out.move_reason.empty())
    out.move_reason =
        with_retries(ArmRole::Move, 0x2000, move_hits, [&](const Eigen::VectorXd& start, std::uint64_t rng) {
          Grasp g = base_grasp();
          Eigen::VectorXd from = start;
          std::string why;
          for (std::size_t t = 0; t < steps && why.empty(); ++t) {
            const Eigen::Isometry3d pose = translated(c.pose, sp.timesteps[t]);
            Eigen::VectorXd q;
            why = arm_at(ArmRole::Move, pose, sp.timesteps[t], from, rng + t, q, move_hits);
            g.poses.push_back(pose);
            g.q.push_back(q);
            from = q;
          }
          if (why.empty() && !retract(ArmRole::Move, g.q.front(), rng ^ 0x100, g)) why = "retract";
          if (why.empty()) {
            g.collide_move = names(s, move_hits);
            out.move = std::move(g);
          }
          return why;
        });
  return out;
}

void Checker::add_motion_conflicts(Grasp& grasp) {
  const Scene& s = scene_;
  const Arm& arm = s.workcell->hold();
  const ArmBodies& ab = s.arms[static_cast<int>(ArmRole::Hold)];
  const GripperBodies g = gripper_bodies(arm.gripper, check_ratio(arm.gripper, grasp.ratio, s.options.ratio_margin),
                                         s.workcell->buffers);
  std::vector<Placed> bodies = place_all(g.buffered, grasp.poses.front());
  for (const auto& l : place_arm(arm, ab.buffered, ab.link, grasp.q.front()))
    if (ab.joint[l.tag] >= 0) bodies.push_back(l);
  const Aabb all = union_box(bodies);
  std::vector<std::string> extra;
  for (std::size_t j = 0; j < s.parts.size(); ++j) {
    const auto& steps = s.parts[j].timesteps;
    bool hit = false;
    for (std::size_t t = 1; t < steps.size() && !hit; ++t) {
      const Aabb box = s.part_box(static_cast<int>(j), steps[t]);
      if (!all.overlaps(box)) continue;
      for (const auto& b : bodies)
        if (touches_part(b, *s.parts[j].part->bvh, s.centre + steps[t], box, tally)) {
          hit = true;
          break;
        }
    }
    if (hit) extra.push_back(s.parts[j].part->id);
  }
  std::vector<std::string> merged;
  std::set_union(grasp.hold_move.begin(), grasp.hold_move.end(), extra.begin(), extra.end(),
                 std::back_inserter(merged));
  grasp.hold_move = std::move(merged);
}

}  // namespace tandem::planner::grasps
