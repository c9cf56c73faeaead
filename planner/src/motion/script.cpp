// The command script (SPEC 7.3) in assembly order. The script tracks where both arms and every part are, so each
// arm task knows its frozen world; everything but the free middles is solved here, in order: pickups by IK from rest,
// the Cartesian walks that take an arm from a contact to buffered clearance (lifts off the fixture, backing off a
// grasp, moving away from the assembly along the disassembly direction), insertions and retracts.
#include <algorithm>

#include "stage.h"
#include "tandem/planner/error.h"
#include "tandem/planner/random.h"

namespace tandem::planner::motion {
namespace {

constexpr ArmRole kMove = ArmRole::Move, kHold = ArmRole::Hold;
int idx(ArmRole r) { return static_cast<int>(r); }

IkOptions cartesian_ik() {
  // Straight segments follow the previous solution: a restart could jump to another branch mid-segment.
  IkOptions o;
  o.perturbed_restarts = 0;
  o.random_restarts = 0;
  o.diagnose_joint_limits = false;
  return o;
}

IkOptions pickup_ik() {
  IkOptions o;
  o.diagnose_joint_limits = false;
  return o;
}

Eigen::Vector3d back_of(const Eigen::Isometry3d& gripper) { return -(gripper.linear() * Eigen::Vector3d::UnitZ()); }

/// One leg of a walk: a world direction. `off_ground_only`: the leg ends once the state is clear of everything
/// but the buffered ground (the next leg lifts the part).
struct Leg {
  Eigen::Vector3d dir;
  bool off_ground_only = false;
};

// Thrown once the failure is recorded, to unwind to build().
struct Stop {};

class Builder {
 public:
  Builder(const World& world, const PrecedenceResult& precedence, const GraspResult& grasps,
          const SequenceResult& sequence, const CancelToken& cancel)
      : w_(world),
        precedence_(precedence),
        grasps_(grasps),
        sequence_(sequence),
        cancel_(cancel),
        ik_{world.workcell->move().make_ik(world.workcell->move().motion_limits, cartesian_ik()),
            world.workcell->hold().make_ik(world.workcell->hold().motion_limits, cartesian_ik())},
        pick_ik_{world.workcell->move().make_ik(world.workcell->move().motion_limits, pickup_ik()),
                 world.workcell->hold().make_ik(world.workcell->hold().motion_limits, pickup_ik())} {
    for (ArmRole a : {kMove, kHold}) {
      arms_[idx(a)].q = world.workcell->arm(a).rest;
      arms_[idx(a)].opening = kOpenRatioRest;
    }
    for (std::size_t i = 0; i < world.ids.size(); ++i) parts_.push_back({PartPlace::Fixture, {}, world.pickup[i]});
  }

  Script build() {
    try {
      run();
    } catch (const Stop&) {
    }
    return std::move(script_);
  }

 private:
  struct PartState {
    PartPlace place;
    std::optional<ArmRole> arm;
    Eigen::Isometry3d pose;
  };

  void run() {
    const auto& steps = sequence_.steps;
    if (steps.empty()) return;
    // Step 0: the hold arm brings the first part to the assembly and keeps holding it.
    step_ = 0;
    const Grasp& h0 = grasp(steps[0].hold_part, steps[0].hold_grasp, kHold);
    pick(kHold, steps[0].hold_part, h0, {});
    motion(kHold, TaskKind::Transfer, steps[0].hold_part, h0.q.front(), {{up()}}, {{up()}}, true);
    for (std::size_t k = 0; k < steps.size(); ++k) {
      cancel_.throw_if_cancelled();
      step_ = static_cast<int>(k);
      assemble(steps[k], k == 0);
      if (k + 1 == steps.size()) {
        finish();
      } else {
        if (steps[k + 1].hold_part != steps[k].hold_part || steps[k + 1].hold_grasp != steps[k].hold_grasp)
          change_hold(steps[k + 1], steps[k].move_part);
        const Grasp& next = grasp(steps[k + 1].move_part, steps[k + 1].move_grasp, kMove);
        release(kMove, retract_ratio(w_.workcell->move().gripper, next.ratio));
      }
    }
  }

  // The move arm picks the step's part, carries it to the pre-insertion pose and inserts it.
  void assemble(const SequenceStep& s, bool first) {
    const Grasp& g = grasp(s.move_part, s.move_grasp, kMove);
    pick(kMove, s.move_part, g, first ? std::vector<Leg>{} : std::vector<Leg>{{back()}});
    const Eigen::Vector3d away = direction_of(s.move_part);
    motion(kMove, TaskKind::Transfer, s.move_part, g.q.back(), {{up()}}, {{away, true}, {up()}}, true);
    insert(s.move_part, g);
  }

  // While the move arm holds the part just inserted (`inserted`), the hold arm lets go and takes the next step's
  // hold grasp — on that very part when the sequence hands it over.
  void change_hold(const SequenceStep& next, const std::string& inserted) {
    const Grasp& h = grasp(next.hold_part, next.hold_grasp, kHold);
    const double open = retract_ratio(w_.workcell->hold().gripper, h.ratio);
    release(kHold, open);
    gripper(kHold, open, next.hold_part);
    const TaskKind kind = next.hold_part == inserted ? TaskKind::Handover : TaskKind::Switch;
    motion(kHold, kind, next.hold_part, h.q.front(), {{back()}}, {{back_of(h.poses.front())}}, false);
    close_on(kHold, next.hold_part, h, h.poses.front());
  }

  // After the last insertion: the hold arm lets go and returns to rest, then the move arm.
  void finish() {
    for (ArmRole a : {kHold, kMove}) {
      release(a, std::nullopt);
      motion(a, TaskKind::Transit, "", w_.workcell->arm(a).rest, {{back()}}, {}, false);
      gripper(a, kOpenRatioRest, "");
    }
  }

  // --- state ---------------------------------------------------------------------------------------------------

  Eigen::Vector3d up() const { return Eigen::Vector3d::UnitZ(); }
  // A zero direction: the walk backs the gripper off along its own −z axis at the walk's first state.
  static Eigen::Vector3d back() { return Eigen::Vector3d::Zero(); }

  const Grasp& grasp(const std::string& part, int id, ArmRole role) const {
    for (const PartGrasps& p : grasps_.parts) {
      if (p.id != part) continue;
      for (const Grasp& g : role == kMove ? p.move : p.hold)
        if (g.id == id) return g;
    }
    throw InputError("motion: the sequence names " + std::string(to_string(role)) + " grasp " + std::to_string(id) +
                     " of part '" + part + "', which the grasp result does not have");
  }

  Eigen::Vector3d direction_of(const std::string& part) const {
    for (const PartMotion& m : precedence_.parts)
      if (m.id == part && m.direction) return *m.direction;
    throw InputError("motion: part '" + part + "' is inserted by the move arm but has no disassembly direction");
  }

  int part_index(const std::string& id) const {
    const int i = w_.index(id);
    if (i < 0) throw InputError("motion: the sequence names part '" + id + "', which is not in the assembly");
    return i;
  }

  Frozen frozen(ArmRole a) const {
    Frozen f;
    f.arm = a;
    const ArmState& s = arms_[idx(a)];
    f.opening = s.opening;
    if (s.held) {
      f.held = w_.index(s.held->part);
      f.held_in_gripper = s.held->in_gripper.isometry();
    }
    for (std::size_t i = 0; i < parts_.size(); ++i)
      if (static_cast<int>(i) != f.held) f.still.emplace_back(static_cast<int>(i), parts_[i].pose);
    f.other_q = arms_[idx(other_arm(a))].q;
    f.other_opening = arms_[idx(other_arm(a))].opening;
    return f;
  }

  MotionTask& add_task(ArmRole a, TaskKind kind, const std::string& part) {
    MotionTask t;
    t.arm = a;
    t.kind = kind;
    t.part = part;
    t.step = step_;
    t.start = arms_;
    for (std::size_t i = 0; i < parts_.size(); ++i)
      t.parts.push_back({w_.ids[i], parts_[i].place, parts_[i].arm, Pose::from(parts_[i].pose)});
    const Arm& arm = w_.workcell->arm(a);
    t.opening_from = t.opening_to = arms_[idx(a)].opening;
    t.width_from_m = t.width_to_m = arm.gripper.width_for_ratio(t.opening_from);
    if (kind != TaskKind::Gripper)
      for (const ChainJoint& j : arm.robot->joints()) t.joint_names.push_back(std::string(to_string(a)) + "_" + j.name);
    script_.tasks.push_back(std::move(t));
    return script_.tasks.back();
  }

  [[noreturn]] void fail(ArmRole a, TaskKind kind, const std::string& part, const std::string& reason) {
    MotionFailure f;
    f.step = step_;
    f.arm = a;
    f.kind = kind;
    f.part = part;
    f.start = start_;
    f.goal = goal_;
    f.reason = reason;
    script_.failure = std::move(f);
    throw Stop{};
  }

  void count(const Checker& c) {
    script_.counters.validity_checks += c.checks;
    script_.counters.collision_queries += c.tally.collision_queries;
  }

  IkResult solve(IkSolver& ik, ArmRole a, const Eigen::Isometry3d& gripper, const Eigen::VectorXd& seed,
                 std::uint64_t rng) {
    ++script_.counters.ik_calls;
    return ik.solve(w_.workcell->arm(a).ee_pose(gripper), seed, rng);
  }

  // --- commands ------------------------------------------------------------------------------------------------

  void gripper(ArmRole a, double to, const std::string& part) {
    ArmState& s = arms_[idx(a)];
    if (std::abs(s.opening - to) < 1e-12) return;
    MotionTask& t = add_task(a, TaskKind::Gripper, part);
    t.opening_to = to;
    t.width_to_m = w_.workcell->arm(a).gripper.width_for_ratio(to);
    s.opening = to;
  }

  // Opens to the retract ratio, moves to the pickup and closes on the part (it is then held by the arm).
  void pick(ArmRole a, const std::string& part, const Grasp& g, const std::vector<Leg>& head) {
    const Arm& arm = w_.workcell->arm(a);
    const int p = part_index(part);
    gripper(a, retract_ratio(arm.gripper, g.ratio), part);
    const Eigen::Isometry3d target = w_.pickup[p] * w_.assembled.inverse() * g.poses.front();
    const Eigen::VectorXd q = pickup_q(a, part, target);
    motion(a, TaskKind::Transit, part, q, head, {{back_of(target)}}, false);
    close_on(a, part, g, g.poses.front());
  }

  // Closes the gripper on `part` with grasp `g` whose pose on the assembled part is `assembled_grasp`.
  void close_on(ArmRole a, const std::string& part, const Grasp& g, const Eigen::Isometry3d& assembled_grasp) {
    gripper(a, g.ratio, part);
    const int p = part_index(part);
    arms_[idx(a)].held = HeldPart{part, Pose::from(assembled_grasp.inverse() * w_.assembled)};
    grasp_[idx(a)] = &g;
    if (parts_[p].place != PartPlace::Held) {
      parts_[p].place = PartPlace::Held;
      parts_[p].arm = a;
    }
  }

  Eigen::VectorXd pickup_q(ArmRole a, const std::string& part, const Eigen::Isometry3d& target) {
    const Arm& arm = w_.workcell->arm(a);
    Checker checker(w_, frozen(a));
    std::string why = "unreachable";
    const std::uint64_t seed =
        SplitMix(w_.options.seed ^ stable_hash("pickup/" + std::string(to_string(a)) + "/" + part)).next();
    for (int attempt = 0; attempt < 5; ++attempt) {
      SplitMix r(seed + static_cast<std::uint64_t>(attempt));
      const Eigen::VectorXd start =
          attempt == 0 ? arm.rest : uniform_in(pick_ik_[idx(a)].bounds(), [&] { return r.uniform(); });
      const IkResult ik = solve(pick_ik_[idx(a)], a, target, start, r.next());
      if (!ik.solved()) continue;
      if (const Hit h = checker.check(ik.q, false)) {
        why = "every solution collides (" + checker.describe(h) + ")";
        continue;
      }
      count(checker);
      return ik.q;
    }
    count(checker);
    start_ = arms_[idx(a)].q;
    goal_.resize(0);
    fail(a, TaskKind::Transit, part, "no IK solution for the pickup of part " + part + ": " + why);
  }

  // Walks the gripper from q0 along the legs in Cartesian steps (IK from the previous state) until a state passes
  // the buffered check. Every state passes the unbuffered check, except that the held part may keep touching what
  // it touched at q0 for the first `contact_m` of travel. Sets `clear` when the walk ended in buffered clearance.
  std::vector<Eigen::VectorXd> walk(Checker& c, const Eigen::VectorXd& q0, const std::vector<Leg>& legs,
                                    double contact_m, bool& clear, const char* end, TaskKind kind,
                                    const std::string& part, Checker* also = nullptr) {
    // `also`: the same world with another gripper opening, which must be clear too (the opening changes there).
    auto clear_at = [&](const Eigen::VectorXd& q, Allow allow) {
      return c.valid(q, true, allow) && (!also || also->valid(q, true, allow));
    };
    const ArmRole a = c.frozen().arm;
    const MotionOptions& o = w_.options;
    std::vector<Eigen::VectorXd> qs{q0};
    if (const Hit h = c.check(q0, false, {contact_m > 0})) {
      fail(a, kind, part, std::string("the ") + end + " collides: " + c.describe(h));
    }
    clear = clear_at(q0, {});
    if (clear || legs.empty()) return qs;
    const Eigen::Isometry3d g0 = c.gripper_pose(q0);
    const int per_clear = std::max(1, static_cast<int>(std::lround(o.clear_step_m / o.cartesian_step_m)));
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    std::string blocked;
    for (std::size_t l = 0; l < legs.size() && blocked.empty(); ++l) {
      const Leg& leg = legs[l];
      const Eigen::Vector3d dir = leg.dir.isZero() ? back_of(g0) : leg.dir.normalized();
      const bool ground_only = leg.off_ground_only && l + 1 < legs.size();
      const int steps = static_cast<int>(std::ceil(o.clear_max_m / o.cartesian_step_m));
      for (int k = 1; k <= steps; ++k) {
        offset += o.cartesian_step_m * dir;
        Eigen::Isometry3d target = g0;
        target.translation() += offset;
        const IkResult r = solve(ik_[idx(a)], a, target, qs.back(), 0);
        if (!r.solved()) {
          blocked = "IK found no solution " + std::to_string(offset.norm()) + " m along the walk";
          break;
        }
        if ((r.q - qs.back()).cwiseAbs().maxCoeff() > o.max_joint_jump_rad) {
          blocked = "IK jumped to another branch " + std::to_string(offset.norm()) + " m along the walk";
          break;
        }
        if (const Hit h = c.check(r.q, false, {offset.norm() <= contact_m})) {
          blocked = c.describe(h) + " " + std::to_string(offset.norm()) + " m along the walk";
          break;
        }
        qs.push_back(r.q);
        if (k % per_clear != 0) continue;
        if (ground_only && clear_at(r.q, {false, true})) break;
        if (clear_at(r.q, {})) {
          clear = true;
          return qs;
        }
      }
    }
    // No buffered clearance: the free motion falls back to the unbuffered check, which the last state must pass.
    if (const Hit h = c.check(qs.back(), false))
      fail(a, kind, part,
           "could not leave the contact at the " + std::string(end) + " (" + c.describe(h) +
               (blocked.empty() ? "" : "; " + blocked) + ")");
    return qs;
  }

  // A straight Cartesian segment from q0 to the gripper pose `target` (IK from the previous state, every state
  // checked with `allow`).
  std::vector<Eigen::VectorXd> straight(Checker& c, const Eigen::VectorXd& q0, const Eigen::Isometry3d& target,
                                        Allow allow, TaskKind kind, const std::string& part) {
    const ArmRole a = c.frozen().arm;
    const Eigen::Isometry3d g0 = c.gripper_pose(q0);
    const Eigen::Quaterniond r0(g0.linear()), r1(target.linear());
    const double dist = (target.translation() - g0.translation()).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(dist / w_.options.cartesian_step_m)));
    std::vector<Eigen::VectorXd> qs{q0};
    for (int i = 1; i <= n; ++i) {
      const double f = static_cast<double>(i) / n;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = r0.slerp(f, r1).toRotationMatrix();
      pose.translation() = g0.translation() + f * (target.translation() - g0.translation());
      const IkResult r = solve(ik_[idx(a)], a, pose, qs.back(), 0);
      if (!r.solved()) fail(a, kind, part, "IK found no solution " + std::to_string(f * dist) + " m along");
      if ((r.q - qs.back()).cwiseAbs().maxCoeff() > w_.options.max_joint_jump_rad)
        fail(a, kind, part, "IK jumped to another branch " + std::to_string(f * dist) + " m along");
      if (const Hit h = c.check(r.q, false, allow))
        fail(a, kind, part, c.describe(h) + " " + std::to_string(f * dist) + " m along");
      qs.push_back(r.q);
    }
    return qs;
  }

  // Moves the arm's held part (if any) with its gripper to configuration q.
  void arrive(ArmRole a, const Eigen::VectorXd& q) {
    ArmState& s = arms_[idx(a)];
    s.q = q;
    if (s.held)
      parts_[part_index(s.held->part)].pose = w_.workcell->arm(a).gripper_pose_at(q) * s.held->in_gripper.isometry();
  }

  // An arm task with a free middle: a walk from the start (`head` legs) and one away from the goal (`tail` legs,
  // then reversed), joined later by a free motion. `lift`: the task starts with the held part resting on something.
  void motion(ArmRole a, TaskKind kind, const std::string& part, const Eigen::VectorXd& goal,
              const std::vector<Leg>& head, const std::vector<Leg>& tail, bool lift) {
    MotionTask& task = add_task(a, kind, part);
    Checker c(w_, frozen(a));
    ArmPlan plan;
    plan.task = static_cast<int>(script_.tasks.size()) - 1;
    plan.frozen = c.frozen();
    plan.free = true;
    const Eigen::VectorXd q0 = arms_[idx(a)].q;
    start_ = q0;
    goal_ = goal;
    const double contact = lift ? w_.options.lift_contact_m : 0.0;
    bool head_clear = false, tail_clear = false;
    plan.head = walk(c, q0, head, contact, head_clear, "start", kind, part);
    plan.tail = walk(c, goal, tail, 0.0, tail_clear, "goal", kind, part);
    std::reverse(plan.tail.begin(), plan.tail.end());
    plan.buffered = head_clear && tail_clear;
    plan.head_speed_m_s = plan.tail_speed_m_s = w_.options.cartesian_speed_m_s;
    if (lift) {
      plan.window_with = c.held_contacts(q0);
      if (!plan.window_with.empty()) plan.lift_window_m = w_.options.lift_contact_m;
    }
    task.buffered = plan.buffered;
    count(c);
    script_.plans.push_back(std::move(plan));
    arrive(a, goal);
  }

  // The move arm pushes its part from the pre-insertion pose to the assembled pose along the straight path.
  void insert(const std::string& part, const Grasp& g) {
    add_task(kMove, TaskKind::Insert, part);
    Checker c(w_, frozen(kMove));
    ArmPlan plan;
    plan.task = static_cast<int>(script_.tasks.size()) - 1;
    plan.frozen = c.frozen();
    start_ = arms_[idx(kMove)].q;
    goal_.resize(0);
    plan.head = straight(c, start_, g.poses.front(), {true}, TaskKind::Insert, part);
    plan.head_speed_m_s = w_.options.insert_speed_m_s;
    plan.whole_window = true;
    for (std::size_t i = 0; i < parts_.size(); ++i)
      if (parts_[i].place != PartPlace::Fixture && w_.ids[i] != part) plan.window_with.push_back(w_.ids[i]);
    plan.window_with.push_back("table");
    count(c);
    const Eigen::VectorXd end = plan.head.back();
    script_.plans.push_back(std::move(plan));
    arrive(kMove, end);
  }

  // Opens the gripper to the retract ratio (the part stays where it is), backs off to the grasp's retract pose and
  // on along the same axis until the gripper is clear at this opening and at `next_opening`, the one it takes next.
  void release(ArmRole a, std::optional<double> next_opening) {
    ArmState& s = arms_[idx(a)];
    const std::string part = s.held->part;
    const Grasp& g = *grasp_[idx(a)];
    gripper(a, retract_ratio(w_.workcell->arm(a).gripper, g.ratio), part);
    const int p = part_index(part);
    s.held.reset();
    const ArmState& o = arms_[idx(other_arm(a))];
    if (o.held && o.held->part == part) {
      parts_[p].arm = other_arm(a);
    } else {
      parts_[p] = {PartPlace::Assembled, {}, w_.assembled};
    }
    add_task(a, TaskKind::Retract, part);
    Checker c(w_, frozen(a));
    ArmPlan plan;
    plan.task = static_cast<int>(script_.tasks.size()) - 1;
    plan.frozen = c.frozen();
    start_ = s.q;
    goal_ = g.q_retract;
    plan.head = straight(c, s.q, g.retract, {}, TaskKind::Retract, part);
    Frozen next = plan.frozen;
    if (next_opening) next.opening = *next_opening;
    Checker c_next(w_, next);
    bool clear = false;
    const auto further = walk(c, plan.head.back(), {{back()}}, 0.0, clear, "retract pose", TaskKind::Retract, part,
                              next_opening ? &c_next : nullptr);
    plan.head.insert(plan.head.end(), further.begin() + 1, further.end());
    plan.head_speed_m_s = w_.options.cartesian_speed_m_s;
    count(c);
    count(c_next);
    const Eigen::VectorXd end = plan.head.back();
    script_.plans.push_back(std::move(plan));
    arrive(a, end);
  }

  const World& w_;
  const PrecedenceResult& precedence_;
  const GraspResult& grasps_;
  const SequenceResult& sequence_;
  const CancelToken& cancel_;
  std::array<IkSolver, 2> ik_, pick_ik_;
  std::array<ArmState, 2> arms_;
  std::array<const Grasp*, 2> grasp_{nullptr, nullptr};
  std::vector<PartState> parts_;
  int step_ = 0;
  Script script_;
  Eigen::VectorXd start_, goal_;  // of the arm task being built, for its failure record
};

}  // namespace

Script build_script(const World& world, const PrecedenceResult& precedence, const GraspResult& grasps,
                    const SequenceResult& sequence, const CancelToken& cancel) {
  return Builder(world, precedence, grasps, sequence, cancel).build();
}

}  // namespace tandem::planner::motion
