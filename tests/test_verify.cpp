// The verify stage on a real plan: the peg example through the whole pipeline (its motion.json simulated in Simbody,
// its sub-assembly settled), the verification document's exact round trip, and a failing verdict failing the job.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tandem/fixture/export.h"
#include "tandem/pipeline/pipeline.h"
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
  }
  const auto& sequence = *r.get<planner::SequenceResult>("sequence");
  EXPECT_EQ(v.verification.steps.size(), sequence.steps.size());
  const nlohmann::json doc = r.stage("verify")->document;
  EXPECT_EQ(doc["format"], "tandem.verification/2");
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
                                  planner::load_workcell("panda"), o, ex, cancel, progress);
  EXPECT_EQ(v.status, planner::Status::Failed);
  EXPECT_THAT(v.message, AnyOf(HasSubstr("torque"), HasSubstr("velocity")));
  EXPECT_THAT(v.message, HasSubstr("task "));
}
