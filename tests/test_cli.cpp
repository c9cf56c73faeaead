// The `tandem` command line as a user runs it: real binary, real files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_helpers.h"

using tandem::test::read_json;
using tandem::test::TempDir;
using ::testing::HasSubstr;

namespace {

using tandem::test::CliRun;
CliRun tandem_cli(const std::string& args) { return tandem::test::run_tandem(args); }

}  // namespace

TEST(Cli, ExampleThenPlanLoadWritesReport) {
  TempDir dir;
  const CliRun ex = tandem_cli("example stool --out " + (dir / "stool").string());
  ASSERT_EQ(ex.code, 0) << ex.output;
  const CliRun plan =
      tandem_cli("plan " + (dir / "stool").string() + " --out " + (dir / "out").string() + " --stages load");
  ASSERT_EQ(plan.code, 0) << plan.output;
  EXPECT_THAT(plan.output, HasSubstr("stretcher"));  // the part table
  const auto report = read_json(dir / "out" / "report.json");
  EXPECT_EQ(report["format"], "tandem.report/1");
  EXPECT_EQ(report["status"], "succeeded");
  EXPECT_EQ(report["seed"], 0);
  ASSERT_EQ(report["parts"].size(), 6u);
  EXPECT_EQ(report["stages"][0]["name"], "load");
  EXPECT_GE(report["stages"][0]["seconds"].get<double>(), 0.0);
  for (const auto& p : report["parts"]) {
    EXPECT_GT(p["volume_m3"].get<double>(), 0.0);
    EXPECT_EQ(p["bbox_min"].size(), 3u);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "report.json.tmp"));
}

// The whole pipeline from the command line: every stage's file, the objective in the report, the plan printed.
TEST(Cli, PlanPegWholePipelinePrintsThePlan) {
  TempDir dir;
  ASSERT_EQ(tandem_cli("example peg --out " + (dir / "peg").string()).code, 0);
  const CliRun plan = tandem_cli("plan " + (dir / "peg").string() + " --out " + (dir / "out").string() + " --seed 3");
  ASSERT_EQ(plan.code, 0) << plan.output;
  for (const char* f : {"report.json", "precedence.json", "grasps.json", "sequence.json", "fixture.json",
                        "fixture/fixture.stl", "fixture/pickup.json", "motion.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  const auto sequence = read_json(dir / "out" / "sequence.json");
  ASSERT_EQ(sequence["status"], "succeeded");
  ASSERT_EQ(sequence["steps"].size(), 1u);
  EXPECT_EQ(sequence["steps"][0]["move_part"], "peg");
  EXPECT_EQ(sequence["steps"][0]["hold_part"], "block");  // the block is placed first and held
  EXPECT_EQ(read_json(dir / "out" / "report.json")["objective"], sequence["objective"]);
  EXPECT_THAT(plan.output, HasSubstr("place block first"));
  EXPECT_THAT(plan.output, HasSubstr("1. insert peg"));
  EXPECT_THAT(plan.output, HasSubstr("fixture: board"));
  EXPECT_THAT(plan.output, HasSubstr("motion: "));
  EXPECT_EQ(read_json(dir / "out" / "motion.json")["status"], "succeeded");
  // Verified: the peg comes to rest in its hole, and the summary names the largest settle.
  const auto verification = read_json(dir / "out" / "verification.json");
  EXPECT_EQ(verification["verdict"], "pass");
  const auto& peg = verification["steps"][0]["parts"][1];
  EXPECT_EQ(peg["id"], "peg");
  EXPECT_TRUE(peg["failed"].is_null());
  EXPECT_GE(peg["rest_time_s"].get<double>(), 0.0);
  EXPECT_LT(peg["settle_m"].get<double>(), 3e-3);
  EXPECT_THAT(plan.output, HasSubstr("largest settle: part 'peg' at step 1"));

  // The stability bounds are request options: a settle bound below the peg's sag fails verify naming the part and
  // the bound; a bound that is not a positive number is refused by name.
  const CliRun strict = tandem_cli("plan " + (dir / "peg").string() + " --out " + (dir / "strict").string() +
                                   " --seed 3 --stages verify --option verify.settle_mm=0.000001");
  EXPECT_NE(strict.code, 0);
  EXPECT_THAT(strict.output, HasSubstr("part 'peg' settles"));
  EXPECT_THAT(strict.output, HasSubstr("bounds 1e-06 mm"));
  const CliRun negative = tandem_cli("plan " + (dir / "peg").string() + " --out " + (dir / "neg").string() +
                                     " --seed 3 --stages verify --option verify.drift_deg=-1");
  EXPECT_NE(negative.code, 0);
  EXPECT_THAT(negative.output, HasSubstr("stage_options.verify.drift_deg: expected a number > 0, got -1"));
}

TEST(Cli, PlanBeamReportMatchesSpec) {
  TANDEM_REQUIRE_ASSET(beam, "fabrica/beam");
  TempDir dir;
  const CliRun plan = tandem_cli("plan " + beam.string() + " --out " + dir.path().string() + " --stages load --seed 7");
  ASSERT_EQ(plan.code, 0) << plan.output;
  const auto report = read_json(dir / "report.json");
  EXPECT_EQ(report["seed"], 7);
  EXPECT_EQ(report["input"]["unit"], "cm");
  bool found = false;
  for (const auto& p : report["parts"])
    if (p["id"] == "6") {
      found = true;
      EXPECT_NEAR(p["volume_m3"].get<double>(), 3.146e-5, 0.0051e-6);
      EXPECT_NEAR(p["bbox_max"][0].get<double>(), 0.0762, 1e-4);
    }
  EXPECT_TRUE(found);
}

TEST(Cli, BadInputExitsNonZeroWithOneLineReasonAndFailedReport) {
  TempDir dir;
  const CliRun plan = tandem_cli("plan /nonexistent/assembly --out " + dir.path().string());
  EXPECT_NE(plan.code, 0);
  EXPECT_THAT(plan.output, HasSubstr("tandem: failed: /nonexistent/assembly: assembly folder does not exist"));
  const auto report = read_json(dir / "report.json");
  EXPECT_EQ(report["status"], "failed");
  EXPECT_THAT(report["error"].get<std::string>(), HasSubstr("does not exist"));
  EXPECT_TRUE(report["parts"].empty());
}

TEST(Cli, BadOptionsAreRefusedByName) {
  TempDir dir;
  tandem_cli("example peg --out " + (dir / "peg").string());
  const std::string base = "plan " + (dir / "peg").string() + " --out " + (dir / "o").string();
  CliRun r = tandem_cli(base + " --unit inch");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.output, HasSubstr("--unit: unknown unit 'inch', expected one of mm, cm, m"));
  r = tandem_cli(base + " --stages lunch");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.output, HasSubstr("--stages: unknown stage 'lunch'"));
  r = tandem_cli(base + " --workcell nosuchrobot");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.output, HasSubstr("nosuchrobot"));
  EXPECT_THAT(r.output, HasSubstr("panda"));
  r = tandem_cli("example chair --out " + (dir / "c").string());
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.output, HasSubstr("unknown example 'chair'"));
}

TEST(Cli, UsageErrorsExitTwo) {
  for (const char* cmd : {"plan", "plan /tmp --no-such-flag", "frobnicate", "example peg"}) {
    const CliRun r = tandem_cli(cmd);
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.output;
  }
}

TEST(Cli, EveryCommandPrintsHelp) {
  for (const char* cmd : {"--help", "plan --help", "example --help", "view --help"}) {
    const CliRun r = tandem_cli(cmd);
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_THAT(r.output, HasSubstr("Usage")) << cmd;
  }
}
