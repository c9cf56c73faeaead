// Motion stage: on the shared assemblies (upstream from the pipeline, the pickup scene from the fixture stage) the
// script is complete and joined, every sample is within the joint position, velocity and
// acceleration limits (by finite differences), an independent dense collision re-check (its own FCL models, 1°
// steps) finds nothing outside the declared contact windows and never the two arms touching, insertions end at the
// assembled pose, and motion.json is deterministic for 1 and 2 workers and round-trips exactly. A constructed
// handover, cancellation and the failure report are tested on their own.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "tandem/fixture/export.h"
#include "tandem/fixture/fixture.h"
#include "tandem/pipeline/pipeline.h"
#include "tandem/planner/error.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/planner/motion.h"
#include "test_helpers.h"

using namespace tandem::planner;
using ::testing::HasSubstr;

namespace {

constexpr double kLimitTol = 1e-2;  // finite differences of 100 Hz samples against the limits
constexpr double kOneDegree = M_PI / 180.0;
constexpr double kClosedSlack = 0.01;  // opening ratio; 0.4 mm per Panda finger

// The upstream results, from the pipeline as a user runs it.
struct Inputs {
  Assembly assembly;
  PrecedenceResult precedence;
  GraspResult grasps;
  SequenceResult sequence;
  Workcell workcell;
};

std::optional<Inputs> upstream(const std::filesystem::path& dir, std::string& why) {
  tandem::pipeline::PlanOptions opt;
  opt.until = "sequence";
  ThreadPoolExecutor ex(2);
  CancelToken cancel;
  NullProgress progress;
  const auto r = tandem::pipeline::run_plan(dir, opt, ex, cancel, progress);
  if (r.status != Status::Succeeded) {
    why = std::string("the pipeline stops before motion: ") + to_string(r.status) + " (" + r.error.substr(0, 200) + ")";
    return std::nullopt;
  }
  return Inputs{*r.assembly(), *r.get<PrecedenceResult>("precedence"), *r.get<GraspResult>("grasps"),
                *r.get<SequenceResult>("sequence"), load_workcell(opt.workcell)};
}

// The fixture stage's pickup scene for these inputs (rebuilt when a test changes the sequence).
PickupScene pickup_for(const Inputs& in) {
  ThreadPoolExecutor ex(2);
  CancelToken cancel;
  NullProgress progress;
  const auto f = tandem::fixture::plan_fixture(in.assembly, in.precedence, in.grasps, in.sequence, in.workcell, {}, ex,
                                               cancel, progress);
  if (f.status != Status::Succeeded) throw std::runtime_error("fixture: " + f.message);
  return tandem::fixture::pickup_scene(f);
}

MotionResult plan(const Inputs& in, const PickupScene& pickup, Executor& ex, MotionOptions options = {}) {
  CancelToken cancel;
  NullProgress progress;
  return plan_motion(in.assembly, in.precedence, in.grasps, in.sequence, in.workcell, pickup, options, ex, cancel,
                     progress);
}

// --- the independent collision oracle ------------------------------------------------------------------------
// Written apart from the planner's checker: its own FCL BVH models of the unbuffered link hulls, gripper pieces and
// parts, no buffers, no workspace shell, every pair tested (boxes only to skip far pairs).

using Model = fcl::BVHModel<fcl::OBBRSSd>;

std::shared_ptr<Model> model_of(const TriMesh& m) {
  auto b = std::make_shared<Model>();
  b->beginModel();
  for (const auto& f : m.faces) b->addTriangle(m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
  b->endModel();
  b->computeLocalAABB();
  return b;
}

struct Body {
  std::shared_ptr<Model> model;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Aabb box;
  std::string name;  // "move link 3", "hold gripper", part id, "fixture"
};

Aabb world_box(const Model& m, const Eigen::Isometry3d& pose) {
  Aabb b;
  const auto& a = m.aabb_local;
  for (int c = 0; c < 8; ++c)
    b.extend(pose * Eigen::Vector3d(c & 1 ? a.max_[0] : a.min_[0], c & 2 ? a.max_[1] : a.min_[1],
                                    c & 4 ? a.max_[2] : a.min_[2]));
  return b;
}

bool hit(const Body& a, const Body& b) {
  if (!a.box.overlaps(b.box)) return false;
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(a.model.get(), a.pose, b.model.get(), b.pose, req, res);
  return res.isCollision();
}

class Oracle {
 public:
  Oracle(const Inputs& in, const PickupScene& pickup) : in_(in) {
    for (const Part& p : in.assembly.parts) parts_[p.id] = model_of(p.mesh);
    if (!pickup.fixture.faces.empty()) fixture_ = model_of(pickup.fixture);
    table_ = std::make_shared<fcl::Boxd>(100.0, 100.0, 1.0);
    for (int a = 0; a < 2; ++a) {
      const Arm& arm = in.workcell.arms[a];
      for (std::size_t l = 0; l < arm.robot->links().size(); ++l)
        for (const auto& piece : arm.robot->links()[l].convex) {
          link_models_[a].push_back(model_of(piece));
          link_of_[a].push_back(static_cast<int>(l));
        }
      // Pairs to test for self-collision and arm vs own gripper: not adjacent and not touching at rest.
      const auto rest = links(a, arm.rest);
      const auto grip = gripper(a, arm.rest, kOpenRatioRest);
      for (std::size_t i = 0; i < rest.size(); ++i) {
        const int ji = joint(a, i);
        for (std::size_t j = i + 1; j < rest.size(); ++j)
          if (std::abs(ji - joint(a, j)) > 1 && !hit(rest[i], rest[j])) self_[a].emplace_back(i, j);
        bool touches = false;
        for (const auto& g : grip) touches = touches || hit(rest[i], g);
        if (ji >= 0 && ji < arm.robot->dof() - 1 && !touches) own_gripper_[a].push_back(i);
      }
    }
  }

  // "" when the state is collision-free; otherwise the first pair found. The task's arm moves; the other arm and
  // the part it holds stand still. `contact_with`: bodies the moving arm's held part may touch (in a window).
  std::string check(const MotionTask& t, const std::array<Eigen::VectorXd, 2>& q,
                    const std::set<std::string>& contact_with) {
    const int mover = static_cast<int>(t.arm), other = 1 - mover;
    std::array<std::vector<Body>, 2> arm_bodies, grip;
    for (int a = 0; a < 2; ++a) {
      arm_bodies[a] = links(a, q[a]);
      // A gripper closed on a part has its pads on the part's faces; a neighbour flush with those faces is touched
      // at zero depth (the pad's corner lies on both surfaces), not entered: test closed grippers 0.4 mm open.
      const double opening = a == mover ? t.opening_from : t.start[a].opening;
      grip[a] = gripper(a, q[a], t.start[a].held ? opening + kClosedSlack : opening);
    }
    std::vector<Body> still;
    auto add_part = [&](const std::string& id, const Eigen::Isometry3d& pose) {
      Body b;
      b.model = parts_.at(id);
      b.pose = pose;
      b.box = world_box(*b.model, b.pose);
      b.name = id;
      still.push_back(b);
    };
    for (const PartPlacement& p : t.parts)
      if (p.place != PartPlace::Held) add_part(p.part, p.pose.isometry());
    const std::string other_part = t.start[other].held ? t.start[other].held->part : "";
    if (!other_part.empty())
      add_part(other_part,
               in_.workcell.arms[other].gripper_pose_at(q[other]) * t.start[other].held->in_gripper.isometry());
    if (fixture_) still.push_back({fixture_, Eigen::Isometry3d::Identity(), world_box(*fixture_, {}), "fixture"});
    std::optional<Body> held;
    if (t.start[mover].held) {
      Body b;
      b.model = parts_.at(t.start[mover].held->part);
      b.pose = in_.workcell.arms[mover].gripper_pose_at(q[mover]) * t.start[mover].held->in_gripper.isometry();
      b.box = world_box(*b.model, b.pose);
      b.name = "held part " + t.start[mover].held->part;
      held = b;
    }
    for (int a = 0; a < 2; ++a) {
      // The table: links (but the base link) and grippers may not reach below its top.
      for (std::size_t i = 0; i < arm_bodies[a].size(); ++i)
        if (joint(a, i) >= 0 && on_table(arm_bodies[a][i], in_.workcell.table_z))
          return arm_bodies[a][i].name + " vs table";
      for (const auto& g : grip[a])
        if (on_table(g, in_.workcell.table_z)) return g.name + " vs table";
      for (const auto& [i, j] : self_[a])
        if (hit(arm_bodies[a][i], arm_bodies[a][j])) return arm_bodies[a][i].name + " vs " + arm_bodies[a][j].name;
      for (std::size_t i : own_gripper_[a])
        for (const auto& g : grip[a])
          if (hit(arm_bodies[a][i], g)) return arm_bodies[a][i].name + " vs " + g.name;
      for (const Body& s : still) {
        if (a == other && s.name == other_part) continue;  // what the standing arm holds
        for (const auto& l : arm_bodies[a])
          if (hit(l, s)) return l.name + " vs " + s.name;
        for (const auto& g : grip[a])
          if (hit(g, s)) return g.name + " vs " + s.name;
      }
    }
    if (held) {
      const int dof = in_.workcell.arms[mover].robot->dof();
      for (std::size_t i = 0; i < arm_bodies[mover].size(); ++i)
        if (joint(mover, i) < dof - 1 && hit(arm_bodies[mover][i], *held))
          return arm_bodies[mover][i].name + " vs " + held->name;
      // A part resting on the table touches it with coplanar faces: only reaching into it counts.
      if (!contact_with.count("table") && on_table(*held, in_.workcell.table_z - 1e-4)) return held->name + " vs table";
      for (const Body& s : still)
        if (!contact_with.count(s.name) && hit(*held, s)) return held->name + " vs " + s.name;
    }
    // The two arms against each other: the moving arm with its gripper and part against the standing arm and gripper.
    std::vector<Body> moving = arm_bodies[mover];
    moving.insert(moving.end(), grip[mover].begin(), grip[mover].end());
    if (held) moving.push_back(*held);
    for (const auto& x : moving) {
      for (const auto& y : arm_bodies[other])
        if (hit(x, y)) return x.name + " vs " + y.name;
      for (const auto& y : grip[other])
        if (hit(x, y)) return x.name + " vs " + y.name;
    }
    return "";
  }

 private:
  int joint(int a, std::size_t piece) const { return in_.workcell.arms[a].robot->links()[link_of_[a][piece]].joint; }

  std::vector<Body> links(int a, const Eigen::VectorXd& q) const {
    const Arm& arm = in_.workcell.arms[a];
    const ChainPoses poses = arm.robot->forward(q, arm.base);
    std::vector<Body> out;
    for (std::size_t i = 0; i < link_models_[a].size(); ++i) {
      Body b;
      b.model = link_models_[a][i];
      b.pose = poses.links[link_of_[a][i]];
      b.box = world_box(*b.model, b.pose);
      b.name = std::string(to_string(static_cast<ArmRole>(a))) + " " + arm.robot->links()[link_of_[a][i]].name;
      out.push_back(b);
    }
    return out;
  }

  std::vector<Body> gripper(int a, const Eigen::VectorXd& q, double opening) {
    const Arm& arm = in_.workcell.arms[a];
    auto& cached = gripper_models_[a][std::lround(opening * 1e9)];
    if (cached.empty())
      for (const auto& p : arm.gripper.geometry(opening))
        cached.emplace_back(model_of(p.mesh), std::string(to_string(static_cast<ArmRole>(a))) + " gripper " + p.name);
    const Eigen::Isometry3d pose = arm.gripper_pose_at(q);
    std::vector<Body> out;
    for (const auto& [model, name] : cached) out.push_back({model, pose, world_box(*model, pose), name});
    return out;
  }

  bool on_table(const Body& b, double top) const {
    if (b.box.min.z() >= top) return false;
    Eigen::Isometry3d slab = Eigen::Isometry3d::Identity();
    slab.translation().z() = top - 0.5;
    fcl::CollisionRequestd req;
    fcl::CollisionResultd res;
    fcl::collide(b.model.get(), b.pose, table_.get(), slab, req, res);
    return res.isCollision();
  }

  const Inputs& in_;
  std::map<std::string, std::shared_ptr<Model>> parts_;
  std::shared_ptr<Model> fixture_;
  std::shared_ptr<fcl::Boxd> table_;
  std::array<std::vector<std::shared_ptr<Model>>, 2> link_models_;
  std::array<std::vector<int>, 2> link_of_;
  std::array<std::vector<std::pair<std::size_t, std::size_t>>, 2> self_;
  std::array<std::vector<std::size_t>, 2> own_gripper_;
  std::array<std::map<long, std::vector<std::pair<std::shared_ptr<Model>, std::string>>>, 2> gripper_models_;
};

// --- the checks --------------------------------------------------------------------------------------------------

// Every arm task starts where that arm stopped, both arms' recorded start states agree with the script so far, the
// gripper openings chain, and the script starts and ends with both arms at rest, grippers at 0.5.
void check_joined(const Inputs& in, const MotionResult& r) {
  std::array<Eigen::VectorXd, 2> q{in.workcell.move().rest, in.workcell.hold().rest};
  std::array<double, 2> opening{kOpenRatioRest, kOpenRatioRest};
  double t = 0.0;
  for (std::size_t i = 0; i < r.tasks.size(); ++i) {
    const MotionTask& task = r.tasks[i];
    SCOPED_TRACE("task " + std::to_string(i) + " (" + to_string(task.arm) + " " + to_string(task.kind) + ")");
    const int a = static_cast<int>(task.arm);
    EXPECT_NEAR(task.start_s, t, 1e-9);
    t += task.duration_s;
    for (int b = 0; b < 2; ++b) {
      EXPECT_TRUE(task.start[b].q == q[b]) << "start state of the " << to_string(static_cast<ArmRole>(b)) << " arm";
      EXPECT_EQ(task.start[b].opening, opening[b]);
    }
    EXPECT_EQ(task.opening_from, opening[a]);
    if (task.kind == TaskKind::Gripper) {
      EXPECT_TRUE(task.trajectory.times.empty());
      opening[a] = task.opening_to;
      continue;
    }
    ASSERT_FALSE(task.trajectory.positions.empty());
    EXPECT_TRUE(task.trajectory.positions.front() == q[a]) << "does not start where the arm stopped";
    EXPECT_EQ(task.joint_names.size(), static_cast<std::size_t>(in.workcell.arms[a].robot->dof()));
    q[a] = task.trajectory.positions.back();
  }
  EXPECT_NEAR(r.duration_s, t, 1e-6);
  for (int b = 0; b < 2; ++b) {
    EXPECT_TRUE(q[b] == in.workcell.arms[b].rest) << "arm " << b << " does not end at rest";
    EXPECT_EQ(opening[b], kOpenRatioRest);
  }
}

// Positions within the motion limits; velocities and accelerations by finite differences within the limits; at
// rest at both ends of every arm task.
void check_limits(const Inputs& in, const MotionResult& r) {
  double worst_v = 0.0, worst_a = 0.0;
  for (const MotionTask& task : r.tasks) {
    if (task.kind == TaskKind::Gripper) continue;
    const Arm& arm = in.workcell.arm(task.arm);
    const JointBounds b = joint_bounds(*arm.robot, arm.motion_limits);
    Eigen::VectorXd v(arm.robot->dof());
    for (int k = 0; k < v.size(); ++k) v[k] = arm.robot->joints()[k].velocity;
    const Eigen::VectorXd acc = panda_acceleration_limits();
    const auto& tr = task.trajectory;
    const double dt = 1.0 / r.sample_rate_hz;
    EXPECT_NEAR(tr.velocities.front().norm(), 0.0, 1e-12);
    EXPECT_NEAR(tr.velocities.back().norm(), 0.0, 1e-12);
    for (std::size_t k = 0; k < tr.times.size(); ++k) {
      EXPECT_TRUE((tr.positions[k].array() >= b.lower.array() - 1e-9).all() &&
                  (tr.positions[k].array() <= b.upper.array() + 1e-9).all())
          << to_string(task.kind) << " sample " << k << " outside the joint limits";
      if (k > 0) {
        const double h = tr.times[k] - tr.times[k - 1];
        worst_v =
            std::max(worst_v, ((tr.positions[k] - tr.positions[k - 1]) / h).cwiseAbs().cwiseQuotient(v).maxCoeff());
      }
      if (k > 0 && k + 2 < tr.times.size()) {
        const Eigen::VectorXd a = (tr.positions[k + 1] - 2.0 * tr.positions[k] + tr.positions[k - 1]) / (dt * dt);
        worst_a = std::max(worst_a, a.cwiseAbs().cwiseQuotient(acc).maxCoeff());
      }
    }
  }
  EXPECT_LE(worst_v, 1.0 + kLimitTol);
  EXPECT_LE(worst_a, 1.0 + kLimitTol);
  std::printf("[ limits ] worst finite-difference ratio: velocity %.4f, acceleration %.4f\n", worst_v, worst_a);
}

// The dense re-check of every arm task at ≤ 1° joint steps; contacts only inside the declared windows, only of the
// held part with the declared bodies; windows only on insertions (whole task) and at the start of transfers.
void check_collisions(const Inputs& in, const PickupScene& pickup, const MotionResult& r) {
  Oracle oracle(in, pickup);
  std::size_t states = 0;
  for (std::size_t i = 0; i < r.tasks.size(); ++i) {
    const MotionTask& task = r.tasks[i];
    if (task.kind == TaskKind::Gripper) continue;
    SCOPED_TRACE("task " + std::to_string(i) + " (" + to_string(task.arm) + " " + to_string(task.kind) + " " +
                 task.part + ", step " + std::to_string(task.step) + ")");
    for (const ContactWindow& w : task.contacts) {
      if (task.kind == TaskKind::Insert) {
        EXPECT_EQ(w.from_s, 0.0);
        EXPECT_EQ(w.to_s, task.duration_s);
      } else {
        EXPECT_EQ(task.kind, TaskKind::Transfer) << "a contact window outside an insertion or a lift";
        EXPECT_EQ(w.from_s, 0.0);
        EXPECT_LE(w.to_s, 0.1 * task.duration_s + 0.5) << "the lift window is not at the start";
      }
    }
    const int a = static_cast<int>(task.arm);
    std::array<Eigen::VectorXd, 2> q{task.start[0].q, task.start[1].q};
    const auto& tr = task.trajectory;
    for (std::size_t k = 0; k < tr.times.size(); ++k) {
      const int sub =
          k == 0 ? 1
                 : std::max(1, static_cast<int>(std::ceil(
                                   (tr.positions[k] - tr.positions[k - 1]).cwiseAbs().maxCoeff() / kOneDegree)));
      for (int j = 1; j <= sub; ++j) {
        const double f = static_cast<double>(j) / sub;
        q[a] = k == 0 ? tr.positions[0] : (tr.positions[k - 1] + f * (tr.positions[k] - tr.positions[k - 1])).eval();
        const double time = k == 0 ? 0.0 : tr.times[k - 1] + f * (tr.times[k] - tr.times[k - 1]);
        std::set<std::string> with;
        for (const ContactWindow& w : task.contacts)
          if (time >= w.from_s && time <= w.to_s) with.insert(w.with.begin(), w.with.end());
        const std::string why = oracle.check(task, q, with);
        ++states;
        ASSERT_EQ(why, "") << "at " << time << " s";
      }
    }
  }
  std::printf("[ oracle ] %zu states re-checked\n", states);
}

// Each insertion ends with the part at its assembled pose.
void check_insertions(const Inputs& in, const MotionResult& r) {
  std::size_t inserts = 0;
  for (const MotionTask& task : r.tasks) {
    if (task.kind != TaskKind::Insert) continue;
    ++inserts;
    const ArmState& s = task.start[static_cast<int>(task.arm)];
    ASSERT_TRUE(s.held);
    EXPECT_EQ(s.held->part, task.part);
    const Eigen::Isometry3d end =
        in.workcell.arm(task.arm).gripper_pose_at(task.trajectory.positions.back()) * s.held->in_gripper.isometry();
    EXPECT_LT((end.translation() - in.workcell.assembly_centre).norm(), 1e-4) << task.part;
    EXPECT_LT(Eigen::AngleAxisd(end.linear()).angle(), 0.1 * kOneDegree) << task.part;
  }
  EXPECT_EQ(inserts, in.sequence.steps.size());
}

void check_deterministic(const Inputs& in, const PickupScene& pickup, const MotionResult& r) {
  const nlohmann::json doc = motion_json(r);
  SerialExecutor serial;
  ThreadPoolExecutor two(2);
  EXPECT_EQ(motion_json(plan(in, pickup, serial)).dump(), doc.dump()) << "1 worker differs from 2";
  EXPECT_EQ(motion_json(plan(in, pickup, two)).dump(), doc.dump()) << "a second run differs";
  EXPECT_EQ(motion_json(motion_from_json(doc, in.assembly)), doc);
  const auto parsed = nlohmann::json::parse(doc.dump());
  EXPECT_EQ(motion_json(motion_from_json(parsed, in.assembly)).dump(), doc.dump());
}

// The whole battery on one result.
void check_all(const Inputs& in, const PickupScene& pickup, const MotionResult& r) {
  {
    SCOPED_TRACE("1. tasks join");
    check_joined(in, r);
  }
  {
    SCOPED_TRACE("2. limits");
    check_limits(in, r);
  }
  {
    SCOPED_TRACE("3. dense re-check");
    check_collisions(in, pickup, r);
  }
  {
    SCOPED_TRACE("4. insertions end assembled");
    check_insertions(in, r);
  }
}

// Cancels the token when the first arm motion has been planned.
class CancelOnFirstMotion final : public ProgressSink {
 public:
  explicit CancelOnFirstMotion(CancelToken& c) : cancel_(c) {}
  void progress(const std::string&, double, const std::string& message) override {
    if (message.rfind("planned ", 0) == 0 && !fired) {
      fired = true;
      cancel_.cancel();
    }
  }
  bool fired = false;

 private:
  CancelToken& cancel_;
};

// A generated example assembly (no shared assets needed) through the pipeline.
Inputs example_inputs(const std::string& name, tandem::test::TempDir& dir) {
  tandem::fixture::write_example(make_example(name), dir / name);
  std::string why;
  auto in = upstream(dir / name, why);
  if (!in) throw std::runtime_error(name + ": " + why);
  return *in;
}

const std::vector<std::string> kAssemblies = {"beam", "car", "cooling_manifold", "gamepad", "plumbers_block"};

class MotionShared : public ::testing::TestWithParam<std::string> {};

}  // namespace

// Upstream planning takes seconds per assembly and ctest runs each test in a process of its own: one test per
// assembly runs every check on one result.
TEST_P(MotionShared, JoinedWithinLimitsCollisionFreeInsertedDeterministic) {
  TANDEM_REQUIRE_ASSET(dir, "fabrica/" + GetParam());
  std::string why;
  const auto in = upstream(dir, why);
  ASSERT_TRUE(in) << GetParam() << ": " << why;
  const PickupScene pickup = pickup_for(*in);
  ThreadPoolExecutor ex(2);
  const MotionResult r = plan(*in, pickup, ex);
  ASSERT_EQ(r.status, Status::Succeeded) << r.message;
  std::printf("[ %s ] %zu tasks, %llu RRT queries, %.1f s time-optimal vs %.1f s trapezoid\n", GetParam().c_str(),
              r.tasks.size(), static_cast<unsigned long long>(r.counters.queries), r.duration_s,
              r.trapezoid_duration_s);
  EXPECT_LT(r.duration_s, r.trapezoid_duration_s);
  check_all(*in, pickup, r);
  {
    SCOPED_TRACE("5. deterministic, exact round trip");
    check_deterministic(*in, pickup, r);
  }
}

INSTANTIATE_TEST_SUITE_P(Fabrica, MotionShared, ::testing::ValuesIn(kAssemblies),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

// The generated examples, which need no shared assets, through the same battery. The bracket's angle is flush with
// the plate faces the hold fingers clamp: it slides past those fingers on its way in, and once failed motion as
// "held-other-arm" because the standing gripper was tested closed to zero clearance. Clips' last transit once moved
// link 5 into link 7, a pair the motion check skipped because its buffered pieces touch at rest.
class MotionExample : public ::testing::TestWithParam<std::string> {};

TEST_P(MotionExample, JoinedWithinLimitsCollisionFreeInserted) {
  tandem::test::TempDir dir;
  const Inputs in = example_inputs(GetParam(), dir);
  const PickupScene pickup = pickup_for(in);
  ThreadPoolExecutor ex(2);
  const MotionResult r = plan(in, pickup, ex);
  ASSERT_EQ(r.status, Status::Succeeded) << r.message;
  check_all(in, pickup, r);
}

INSTANTIATE_TEST_SUITE_P(Examples, MotionExample, ::testing::Values("peg", "bracket", "clips"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

// The hold arm takes the part the move arm has just inserted, then the move arm lets go.
TEST(Motion, HandoverTakesThePartTheMoveArmHolds) {
  // plumbers_block reaches the paper's f1 4 / f2 2 only through a handover (SPEC 3.7): its plan has one.
  TANDEM_REQUIRE_ASSET(dir, "fabrica/plumbers_block");
  std::string why;
  const auto in = upstream(dir, why);
  ASSERT_TRUE(in) << why;
  const auto& steps = in->sequence.steps;
  const auto step = std::find_if(steps.begin(), steps.end(), [](const SequenceStep& s) { return s.handover; });
  ASSERT_NE(step, steps.end()) << "the plumbers_block sequence has no handover step";
  const std::string given = step->move_part;
  const PickupScene pickup = pickup_for(*in);
  ThreadPoolExecutor ex(2);
  const MotionResult r = plan(*in, pickup, ex);
  ASSERT_EQ(r.status, Status::Succeeded) << r.message;
  check_all(*in, pickup, r);
  std::size_t at = r.tasks.size();
  for (std::size_t i = 0; i < r.tasks.size(); ++i)
    if (r.tasks[i].kind == TaskKind::Handover) {
      EXPECT_EQ(at, r.tasks.size()) << "more than one handover";
      at = i;
    }
  ASSERT_LT(at + 3, r.tasks.size());
  const MotionTask& hand = r.tasks[at];
  EXPECT_EQ(hand.arm, ArmRole::Hold);
  EXPECT_EQ(hand.part, given);
  ASSERT_TRUE(hand.start[0].held) << "the move arm must still hold the part";
  EXPECT_EQ(hand.start[0].held->part, given);
  // Then: the hold gripper closes on it while the move arm holds it, the move gripper opens, the move arm backs off.
  const MotionTask& close = r.tasks[at + 1];
  EXPECT_EQ(close.kind, TaskKind::Gripper);
  EXPECT_EQ(close.arm, ArmRole::Hold);
  EXPECT_LT(close.opening_to, close.opening_from);
  const MotionTask& open = r.tasks[at + 2];
  EXPECT_EQ(open.kind, TaskKind::Gripper);
  EXPECT_EQ(open.arm, ArmRole::Move);
  ASSERT_TRUE(open.start[0].held && open.start[1].held);
  EXPECT_EQ(open.start[0].held->part, given);
  EXPECT_EQ(open.start[1].held->part, given);
  const MotionTask& back = r.tasks[at + 3];
  EXPECT_EQ(back.kind, TaskKind::Retract);
  EXPECT_EQ(back.arm, ArmRole::Move);
  EXPECT_FALSE(back.start[0].held);
  ASSERT_TRUE(back.start[1].held);
  EXPECT_EQ(back.start[1].held->part, given);
}

TEST(Motion, CancelledDuringPlanningThrowsCancelled) {
  tandem::test::TempDir dir;
  const Inputs in = example_inputs("peg", dir);
  const PickupScene pickup = pickup_for(in);
  ThreadPoolExecutor ex(2);
  CancelToken cancel;
  CancelOnFirstMotion sink(cancel);
  EXPECT_THROW(
      plan_motion(in.assembly, in.precedence, in.grasps, in.sequence, in.workcell, pickup, {}, ex, cancel, sink),
      Cancelled);
  EXPECT_TRUE(sink.fired) << "cancelled before any motion was planned";
  CancelToken before;
  before.cancel();
  NullProgress quiet;
  EXPECT_THROW(
      plan_motion(in.assembly, in.precedence, in.grasps, in.sequence, in.workcell, pickup, {}, ex, before, quiet),
      Cancelled);
}

TEST(Motion, AMotionNotFoundFailsNamingTheTask) {
  tandem::test::TempDir dir;
  const Inputs in = example_inputs("peg", dir);
  PickupScene pickup = pickup_for(in);
  // A wall between the fixture and the assembly: no straight joint-space line crosses it, and no query gets time.
  const Box wall{Eigen::Vector3d(-0.4, 0.02, 0.0), Eigen::Vector3d(0.4, 0.04, 0.35)};
  const TriMesh w = rectilinear_solid({wall});
  const int offset = static_cast<int>(pickup.fixture.vertices.size());
  pickup.fixture.vertices.insert(pickup.fixture.vertices.end(), w.vertices.begin(), w.vertices.end());
  for (auto f : w.faces) pickup.fixture.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  MotionOptions options;
  options.query_time_s = 1e-6;
  ThreadPoolExecutor ex(2);
  const MotionResult r = plan(in, pickup, ex, options);
  ASSERT_EQ(r.status, Status::Failed);
  ASSERT_TRUE(r.failure);
  EXPECT_THAT(r.message, HasSubstr("RRT-Connect found no path within")) << r.message;
  EXPECT_THAT(r.message, HasSubstr("step " + std::to_string(r.failure->step + 1)));
  EXPECT_THAT(r.message, HasSubstr(std::string(to_string(r.failure->arm)) + " arm"));
  EXPECT_EQ(r.failure->start.size(), 7);
  EXPECT_EQ(r.failure->goal.size(), 7);
  EXPECT_TRUE(r.tasks.empty());
  const nlohmann::json doc = motion_json(r);
  EXPECT_EQ(doc["status"], "failed");
  EXPECT_EQ(motion_json(motion_from_json(doc, in.assembly)), doc);

  // A pickup beyond reach fails at the script, naming the part.
  PickupScene far = pickup_for(in);
  const std::string part = in.sequence.steps.front().move_part;
  far.part_poses[part].translation() += Eigen::Vector3d(0, 3.0, 0);
  const MotionResult unreachable = plan(in, far, ex);
  ASSERT_EQ(unreachable.status, Status::Failed);
  EXPECT_THAT(unreachable.message, HasSubstr("no IK solution for the pickup of part " + part));
}

TEST(Motion, BadInputsThrowInputErrorNamingTheProblem) {
  tandem::test::TempDir dir;
  const Inputs in = example_inputs("peg", dir);
  PickupScene pickup = pickup_for(in);
  ThreadPoolExecutor ex(2);
  PickupScene missing = pickup;
  missing.part_poses.erase(in.assembly.parts.front().id);
  try {
    plan(in, missing, ex);
    ADD_FAILURE() << "a part without a pickup pose was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no pickup pose for part '" + in.assembly.parts.front().id + "'"));
  }
  Inputs failed = in;
  failed.sequence.status = Status::Infeasible;
  EXPECT_THROW(plan(failed, pickup, ex), InputError);

  const MotionResult r = plan(in, pickup, ex);
  ASSERT_EQ(r.status, Status::Succeeded) << r.message;
  nlohmann::json doc = motion_json(r);
  EXPECT_EQ(motion_json(motion_from_json(doc, in.assembly)), doc);
  nlohmann::json wrong = doc;
  wrong["format"] = "tandem.motion/2";
  try {
    motion_from_json(wrong, in.assembly);
    ADD_FAILURE() << "another format was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected format tandem.motion/1"));
  }
  nlohmann::json stranger = doc;
  stranger["tasks"][0]["parts"][0]["id"] = "no-such-part";
  try {
    motion_from_json(stranger, in.assembly);
    ADD_FAILURE() << "an unknown part was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("part 'no-such-part' is not in the assembly"));
  }
  nlohmann::json short_rows = doc;
  for (auto& t : short_rows["tasks"])
    if (!t["times"].empty()) {
      t["velocities"].erase(t["velocities"].size() - 1);
      break;
    }
  EXPECT_THROW(motion_from_json(short_rows, in.assembly), InputError);
  nlohmann::json broken = doc;
  broken["tasks"][0].erase("arm");
  EXPECT_THROW(motion_from_json(broken, in.assembly), InputError);
}
