// The verify stage on a real plan: the peg example through the whole pipeline (its motion.json simulated in Simbody,
// its sub-assembly settled), the verification document's exact round trip, and a failing verdict failing the job.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tandem/fixture/export.h"
#include "tandem/fixture/fixture.h"
#include "tandem/pipeline/pipeline.h"
#include "tandem/planner/collision/bodies.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/sim/verify.h"
#include "test_helpers.h"

using namespace tandem;
using ::testing::AnyOf;
using ::testing::HasSubstr;

namespace {

// The peg example planned up to `until`, once per process.
const pipeline::PlanResult& peg(const std::string& until) {
  static std::map<std::string, pipeline::PlanResult> runs;
  static test::TempDir dir;
  if (runs.count(until)) return runs[until];
  if (!std::filesystem::exists(dir / "peg")) fixture::write_example(planner::make_example("peg"), dir / "peg");
  pipeline::PlanOptions o;
  o.until = until;
  o.seed = 2;
  planner::ThreadPoolExecutor ex(2);
  planner::CancelToken cancel;
  planner::NullProgress progress;
  return runs[until] = pipeline::run_plan(dir / "peg", o, ex, cancel, progress);
}

}  // namespace

TEST(VerifyStage, PlannedPegTrajectoriesPassAndTheDocumentRoundTrips) {
  const pipeline::PlanResult& r = peg("verify");
  ASSERT_EQ(r.status, planner::Status::Succeeded) << r.error;
  const auto& motion = *r.get<planner::MotionResult>("motion");
  const auto& v = *r.get<sim::VerifyResult>("verify");
  EXPECT_TRUE(v.verification.pass());
  // Every arm motion of motion.json is simulated once, under its own index; gripper commands are not.
  std::size_t arm_motions = 0;
  for (const auto& t : motion.tasks) arm_motions += t.kind != planner::TaskKind::Gripper;
  ASSERT_EQ(v.verification.tasks.size(), arm_motions);
  for (const auto& t : v.verification.tasks) {
    ASSERT_LT(t.index, motion.tasks.size());
    EXPECT_EQ(t.kind, planner::to_string(motion.tasks[t.index].kind));
    EXPECT_LT(t.max_tracking_error, 1e-3) << t.index;
    EXPECT_LE(t.max_torque_ratio, 1.0) << t.index;
    EXPECT_LE(t.max_velocity_ratio, 1.0) << t.index;
    // The scene check saw every simulated configuration and found nothing outside the contact windows.
    EXPECT_EQ(t.scene_checked, t.samples) << t.index;
    EXPECT_EQ(t.contacts_outside_windows, 0u) << t.index << ": " << t.first_contact;
  }
  const auto& sequence = *r.get<planner::SequenceResult>("sequence");
  EXPECT_EQ(v.verification.steps.size(), sequence.steps.size());
  const nlohmann::json doc = r.stage("verify")->document;
  EXPECT_EQ(doc["format"], "tandem.verification/3");
  EXPECT_EQ(doc["verdict"], "pass");
  EXPECT_EQ(sim::verify_json(sim::verify_from_json(doc)), doc);
  EXPECT_THAT(r.stage("verify")->summary.text, HasSubstr("verify: pass"));
}

TEST(VerifyStage, FiveTimesFasterFailsTheStageNamingTheLimit) {
  const pipeline::PlanResult& r = peg("motion");
  ASSERT_EQ(r.status, planner::Status::Succeeded) << r.error;
  planner::MotionResult fast = *r.get<planner::MotionResult>("motion");
  for (auto& t : fast.tasks) {
    for (auto& s : t.trajectory.times) s /= 5.0;
    for (auto& q : t.trajectory.velocities) q *= 5.0;
    for (auto& q : t.trajectory.accelerations) q *= 25.0;
  }
  sim::VerifyOptions o;
  o.check_stability = false;
  planner::ThreadPoolExecutor ex(2);
  planner::CancelToken cancel;
  planner::NullProgress progress;
  const auto v = sim::verify_plan(*r.assembly(), *r.get<planner::SequenceResult>("sequence"), fast,
                                  planner::load_workcell("panda"),
                                  fixture::pickup_scene(*r.get<fixture::FixtureResult>("fixture")), o, ex, cancel,
                                  progress);
  EXPECT_EQ(v.status, planner::Status::Failed);
  EXPECT_THAT(v.message, AnyOf(HasSubstr("torque"), HasSubstr("velocity")));
  EXPECT_THAT(v.message, HasSubstr("task "));
}

// motion.json edited so that the move arm's panda_link4, halfway through its return to rest, passes through the
// inserted peg (the peg's recorded placement moved onto the link): the scene check of the simulated motion fails that
// task "collision", naming the arm link and the part; the same check passes the unedited plan (test above).
TEST(VerifyStage, ArmLinkThroughAPlacedPartFailsCollisionNamingBoth) {
  const pipeline::PlanResult& r = peg("motion");
  ASSERT_EQ(r.status, planner::Status::Succeeded) << r.error;
  const planner::Workcell w = planner::load_workcell("panda");
  nlohmann::json doc = r.stage("motion")->document;
  const auto& tasks = r.get<planner::MotionResult>("motion")->tasks;
  std::size_t edited = tasks.size();
  for (std::size_t i = 0; i < tasks.size(); ++i)
    if (tasks[i].arm == planner::ArmRole::Move && tasks[i].kind == planner::TaskKind::Transit &&
        tasks[i].trajectory.times.size() > 10)
      for (const auto& p : tasks[i].parts)
        if (p.part == "peg" && p.place == planner::PartPlace::Assembled) edited = i;
  ASSERT_LT(edited, tasks.size()) << "no transit of the move arm after the peg is in";
  const planner::MotionTask& task = tasks[edited];
  const Eigen::VectorXd& q = task.trajectory.positions[task.trajectory.positions.size() / 2];
  const auto bodies = planner::collision::arm_bodies(w.move(), w.buffers);
  const auto placed = planner::collision::place_arm(w.move(), bodies.plain, bodies.link, q);
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  bool found = false;
  for (const auto& p : placed) {
    if (w.move().robot->links()[bodies.link[p.tag]].name != "panda_link4") continue;
    for (const auto& v : p.body->vertices) target += p.pose * v;
    target /= static_cast<double>(p.body->vertices.size());  // inside the convex piece
    found = true;
    break;
  }
  ASSERT_TRUE(found);
  const planner::Part& peg_part = *r.assembly()->find("peg");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& v : peg_part.mesh.vertices) centre += v;
  centre /= static_cast<double>(peg_part.mesh.vertices.size());
  std::size_t moved = 0;
  for (auto& p : doc["tasks"][edited]["parts"]) {
    if (p["id"] != "peg") continue;
    ++moved;
    const auto qw = p["pose"]["quaternion_wxyz"].get<std::vector<double>>();
    const Eigen::Quaterniond rot(qw[0], qw[1], qw[2], qw[3]);
    const Eigen::Vector3d t = target - rot.toRotationMatrix() * centre;
    p["pose"]["position"] = {t.x(), t.y(), t.z()};
  }
  ASSERT_EQ(moved, 1u);
  const planner::MotionResult motion = planner::motion_from_json(doc, *r.assembly());
  sim::VerifyOptions o;
  o.check_stability = false;
  planner::ThreadPoolExecutor ex(2);
  planner::CancelToken cancel;
  planner::NullProgress progress;
  const auto v = sim::verify_plan(*r.assembly(), *r.get<planner::SequenceResult>("sequence"), motion, w,
                                  fixture::pickup_scene(*r.get<fixture::FixtureResult>("fixture")), o, ex, cancel,
                                  progress);
  EXPECT_EQ(v.status, planner::Status::Failed);
  std::size_t failing = 0;
  for (const auto& t : v.verification.tasks) {
    if (t.pass) continue;
    ++failing;
    EXPECT_EQ(t.index, edited);
    EXPECT_GT(t.contacts_outside_windows, 0u);
    EXPECT_LT(t.contacts_outside_windows, t.scene_checked);  // the link passes through; it does not stay
    EXPECT_THAT(t.first_contact, ::testing::MatchesRegex("move arm link panda_link[0-9] and part 'peg'"));
    EXPECT_THAT(t.reason, HasSubstr("collision: move arm link"));
  }
  EXPECT_EQ(failing, 1u);
  EXPECT_THAT(v.message, HasSubstr("task " + std::to_string(edited) + " (move arm, transit): collision"));
}
