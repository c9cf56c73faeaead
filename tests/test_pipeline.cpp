// Stage checkpoints: a finished stage's output read back reproduces the run exactly, and a resumed run uses it
// instead of recomputing (what a restarted daemon relies on).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_helpers.h"
#include "tandem/fixture/export.h"
#include "tandem/planner/examples.h"
#include "tandem/planner/pipeline.h"

using namespace tandem::planner;
using tandem::test::TempDir;
using ::testing::HasSubstr;

namespace {

std::string read_file(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct PlanRun {
  PlanResult result;
  std::map<Stage, StageCheckpoint> checkpoints;
};

PlanRun plan(const std::filesystem::path& dir, std::map<Stage, StageCheckpoint> resume = {}) {
  PlanOptions opt;
  opt.until = Stage::Precedence;
  opt.seed = 3;
  opt.resume = std::move(resume);
  PlanRun run;
  opt.on_stage_done = [&](Stage s, const StageCheckpoint& c) { run.checkpoints[s] = c; };
  ThreadPoolExecutor ex(2);
  CancelToken cancel;
  NullProgress progress;
  run.result = run_plan(dir, opt, ex, cancel, progress);
  return run;
}

}  // namespace

TEST(StageCheckpoint, PrecedenceDocumentRoundTripsExactly) {
  TempDir dir;
  tandem::fixture::write_example(make_example("stool"), dir / "stool");
  const PlanRun run = plan(dir / "stool");
  ASSERT_EQ(run.result.status, "succeeded") << run.result.error;
  const nlohmann::json doc = precedence_json(*run.result.precedence);
  EXPECT_EQ(precedence_json(precedence_from_json(doc, *run.result.assembly)).dump(), doc.dump());
  ASSERT_EQ(run.checkpoints.count(Stage::Precedence), 1u);
  EXPECT_EQ(run.checkpoints.at(Stage::Precedence).output.dump(), doc.dump());
}

TEST(StageCheckpoint, SharedAssembliesRoundTripExactly) {
  TANDEM_REQUIRE_ASSET(root, "fabrica");
  for (const char* name : {"beam", "plumbers_block"}) {
    const PlanRun run = plan(root / name);
    ASSERT_EQ(run.result.status, "succeeded") << run.result.error;
    const nlohmann::json doc = precedence_json(*run.result.precedence);
    EXPECT_EQ(precedence_json(precedence_from_json(doc, *run.result.assembly)).dump(), doc.dump()) << name;
  }
}

TEST(StageCheckpoint, ResumedRunReadsTheCheckpointAndWritesTheSameArtifacts) {
  TempDir dir;
  tandem::fixture::write_example(make_example("peg"), dir / "peg");
  const PlanRun first = plan(dir / "peg");
  ASSERT_EQ(first.result.status, "succeeded") << first.result.error;
  write_artifacts(first.result, dir / "a");

  const PlanRun resumed = plan(dir / "peg", first.checkpoints);
  ASSERT_EQ(resumed.result.status, "succeeded") << resumed.result.error;
  EXPECT_EQ(resumed.result.resumed_stages, std::vector<std::string>{"precedence"});
  EXPECT_TRUE(resumed.checkpoints.empty()) << "a resumed stage is not stored again";
  write_artifacts(resumed.result, dir / "b");
  EXPECT_EQ(read_file(dir / "a" / "precedence.json"), read_file(dir / "b" / "precedence.json"));
  EXPECT_EQ(read_file(dir / "a" / "precedence.dot"), read_file(dir / "b" / "precedence.dot"));
  const auto report = nlohmann::json::parse(read_file(dir / "b" / "report.json"));
  EXPECT_EQ(report["stages"][1]["name"], "precedence");
  EXPECT_EQ(report["stages"][1]["resumed"], true);

  // The stored document is what the resumed run uses: an altered checkpoint shows in the result.
  auto altered = first.checkpoints;
  altered.at(Stage::Precedence).output["parts"][1]["distance_m"] = 0.123;
  const PlanRun third = plan(dir / "peg", altered);
  EXPECT_DOUBLE_EQ(third.result.precedence->parts[1].distance_m, 0.123);
}

TEST(StageCheckpoint, CheckpointOfAnotherAssemblyIsRefusedByName) {
  TempDir dir;
  tandem::fixture::write_example(make_example("peg"), dir / "peg");
  tandem::fixture::write_example(make_example("bracket"), dir / "bracket");
  const PlanRun bracket = plan(dir / "bracket");
  ASSERT_EQ(bracket.result.status, "succeeded") << bracket.result.error;
  const PlanRun wrong = plan(dir / "peg", bracket.checkpoints);
  EXPECT_EQ(wrong.result.status, "failed");
  EXPECT_THAT(wrong.result.error, HasSubstr("precedence checkpoint"));
  EXPECT_THAT(wrong.result.error, HasSubstr("which is not in the assembly"));
}
