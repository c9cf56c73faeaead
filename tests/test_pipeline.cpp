// The pipeline and its stage contract: the ordered stage list with needs, checkpoints with exact round trips (a
// resumed run equals an uninterrupted one), checkpoint readers that say what is wrong, per-stage options with the
// job's seed, and a stage registered from outside the pipeline (tests/mock_stage.cpp, linked into this binary).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "mock_stage.h"
#include "tandem/fixture/export.h"
#include "tandem/pipeline/pipeline.h"
#include "tandem/planner/error.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/planner/grasps.h"
#include "tandem/planner/precedence.h"
#include "tandem/planner/sequence.h"
#include "test_helpers.h"

using namespace tandem::planner;
using namespace tandem::pipeline;
using tandem::test::MockResult;
using tandem::test::read_text;
using tandem::test::TempDir;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

namespace {

struct PlanRun {
  PlanResult result;
  std::map<std::string, Checkpoint> checkpoints;  ///< what on_stage_done stored
};

PlanRun plan(const std::filesystem::path& dir, const std::string& until, std::map<std::string, Checkpoint> resume = {},
             std::uint64_t seed = 3, StageOptions stages = {}) {
  PlanOptions opt;
  opt.until = until;
  opt.seed = seed;
  opt.stages = std::move(stages);
  opt.resume = std::move(resume);
  PlanRun run;
  opt.on_stage_done = [&](const std::string& s, const Checkpoint& c) { run.checkpoints[s] = c; };
  ThreadPoolExecutor ex(2);
  CancelToken cancel;
  NullProgress progress;
  run.result = run_plan(dir, opt, ex, cancel, progress);
  return run;
}

std::vector<std::string> names(const std::vector<const Stage*>& stages) {
  std::vector<std::string> out;
  for (const Stage* s : stages) out.push_back(s->name());
  return out;
}

/// The peg example's folder and its run through the sequence stage, made once for the tests that only read them.
struct PegRun {
  TempDir dir;
  PlanRun run;
  PegRun() {
    tandem::fixture::write_example(make_example("peg"), dir / "peg");
    run = plan(dir / "peg", "sequence");
  }
};
const PegRun& peg() {
  static const PegRun p;
  return p;
}

}  // namespace

TEST(StageList, StagesRunInOrderAfterWhatTheyNeed) {
  const auto all = stage_names();
  ASSERT_GE(all.size(), 4u);
  EXPECT_THAT(std::vector<std::string>(all.begin(), all.begin() + 4),
              ElementsAre("load", "precedence", "grasps", "sequence"));
  EXPECT_THAT(names(stages_until("sequence")), ElementsAre("precedence", "grasps", "sequence"));
  EXPECT_THAT(names(stages_until("precedence")), ElementsAre("precedence"));
  EXPECT_TRUE(stages_until("load").empty());
  // The extension's stages come after the built-in ones and run only what they need.
  EXPECT_THAT(names(stages_until("mock")), ElementsAre("precedence", "mock"));
  EXPECT_THAT(names(stages_until("mock_total")), ElementsAre("precedence", "mock", "mock_total"));
  EXPECT_EQ(parse_until("load,grasps"), "grasps");
}

TEST(StageList, UnknownAndUnimplementedStagesAreRefusedByName) {
  try {
    parse_until("lunch");
    FAIL() << "lunch was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--stages: unknown stage 'lunch', expected one of: load, precedence, grasps"));
  }
  for (const char* planned : {"fixture", "motion", "verify"}) {
    if (Registry::instance().find(planned)) continue;
    try {
      parse_until(planned);
      FAIL() << planned << " was accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("--stages: stage '") + planned +
                                      "' is not implemented in this version of tandem (implemented: load, "));
    }
  }
  EXPECT_THROW(parse_until(""), InputError);
}

TEST(StageList, BadRegistrationsAreRefused) {
  auto stage = [](std::string name, std::vector<std::string> needs) {
    return make_stage<int>(std::move(name), std::move(needs), {});
  };
  auto message = [&](std::string name, std::vector<std::string> needs) {
    try {
      Registry::instance().add(stage(std::move(name), std::move(needs)));
    } catch (const std::logic_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message("precedence", {}), HasSubstr("a stage named 'precedence' is registered already"));
  EXPECT_THAT(message("later", {"not_yet"}), HasSubstr("needs 'not_yet', which is not registered before it"));
  EXPECT_THAT(message("load", {}), HasSubstr("reserved or not of the form"));
  EXPECT_THAT(message("Bad Name", {}), HasSubstr("reserved or not of the form"));
}

TEST(StageCheckpoint, PrecedenceDocumentRoundTripsExactly) {
  TempDir dir;
  tandem::fixture::write_example(make_example("stool"), dir / "stool");
  const PlanRun run = plan(dir / "stool", "precedence");
  ASSERT_EQ(run.result.status, Status::Succeeded) << run.result.error;
  const nlohmann::json doc = precedence_json(*run.result.get<PrecedenceResult>("precedence"));
  EXPECT_EQ(precedence_json(precedence_from_json(doc, *run.result.assembly())).dump(), doc.dump());
  ASSERT_EQ(run.checkpoints.count("precedence"), 1u);
  EXPECT_EQ(run.checkpoints.at("precedence").document.dump(), doc.dump());
}

TEST(StageCheckpoint, SharedAssembliesRoundTripExactly) {
  TANDEM_REQUIRE_ASSET(root, "fabrica");
  for (const char* name : {"beam", "plumbers_block"}) {
    const PlanRun run = plan(root / name, "precedence");
    ASSERT_EQ(run.result.status, Status::Succeeded) << run.result.error;
    const nlohmann::json doc = precedence_json(*run.result.get<PrecedenceResult>("precedence"));
    EXPECT_EQ(precedence_json(precedence_from_json(doc, *run.result.assembly())).dump(), doc.dump()) << name;
  }
}

TEST(StageCheckpoint, ResumedRunReadsTheCheckpointAndWritesTheSameArtifacts) {
  TempDir dir;
  tandem::fixture::write_example(make_example("peg"), dir / "peg");
  const PlanRun first = plan(dir / "peg", "precedence");
  ASSERT_EQ(first.result.status, Status::Succeeded) << first.result.error;
  write_artifacts(first.result, dir / "a");

  const PlanRun resumed = plan(dir / "peg", "precedence", first.checkpoints);
  ASSERT_EQ(resumed.result.status, Status::Succeeded) << resumed.result.error;
  ASSERT_NE(resumed.result.stage("precedence"), nullptr);
  EXPECT_TRUE(resumed.result.stage("precedence")->resumed);
  EXPECT_TRUE(resumed.checkpoints.empty()) << "a resumed stage is not stored again";
  write_artifacts(resumed.result, dir / "b");
  EXPECT_EQ(read_text(dir / "a" / "precedence.json"), read_text(dir / "b" / "precedence.json"));
  EXPECT_EQ(read_text(dir / "a" / "precedence.dot"), read_text(dir / "b" / "precedence.dot"));
  const auto report = tandem::test::read_json(dir / "b" / "report.json");
  EXPECT_EQ(report["stages"][1]["name"], "precedence");
  EXPECT_EQ(report["stages"][1]["resumed"], true);

  // The stored document is what the resumed run uses: an altered checkpoint shows in the result.
  auto altered = first.checkpoints;
  altered.at("precedence").document["parts"][1]["distance_m"] = 0.123;
  const PlanRun third = plan(dir / "peg", "precedence", altered);
  EXPECT_DOUBLE_EQ(third.result.get<PrecedenceResult>("precedence")->parts[1].distance_m, 0.123);
}

// Grasp poses are read back from their rotation matrices, so the sequence stage resumed after the grasps
// checkpoint computes the plan of an uninterrupted run bit for bit (with quaternions only, f4 changed in its last
// digits).
TEST(StageCheckpoint, GraspsCheckpointIsExactSoTheSequenceResumesToTheSameBytes) {
  const PegRun& p = peg();
  ASSERT_EQ(p.run.result.status, Status::Succeeded) << p.run.result.error;
  const nlohmann::json grasps = p.run.checkpoints.at("grasps").document;
  EXPECT_EQ(grasps_json(grasps_from_json(grasps, *p.run.result.assembly())).dump(), grasps.dump());
  auto resume = p.run.checkpoints;
  resume.erase("sequence");
  const PlanRun resumed = plan(p.dir / "peg", "sequence", resume);
  ASSERT_EQ(resumed.result.status, Status::Succeeded) << resumed.result.error;
  EXPECT_TRUE(resumed.result.stage("grasps")->resumed);
  EXPECT_FALSE(resumed.result.stage("sequence")->resumed);
  EXPECT_EQ(resumed.checkpoints.at("sequence").document.dump(), p.run.checkpoints.at("sequence").document.dump());
}

TEST(StageCheckpoint, CheckpointOfAnotherAssemblyIsRefusedByName) {
  TempDir dir;
  tandem::fixture::write_example(make_example("bracket"), dir / "bracket");
  const PlanRun bracket = plan(dir / "bracket", "precedence");
  ASSERT_EQ(bracket.result.status, Status::Succeeded) << bracket.result.error;
  const PlanRun wrong = plan(peg().dir / "peg", "precedence", bracket.checkpoints);
  EXPECT_EQ(wrong.result.status, Status::Failed);
  EXPECT_THAT(wrong.result.error, HasSubstr("precedence checkpoint: base_part names part 'plate'"));
  EXPECT_THAT(wrong.result.error, HasSubstr("which is not in the assembly"));
}

// A checkpoint of an older document format (a job resumed after an upgrade, such as tandem.verification/1 before the
// rest/settle/drift bounds) is not misread: its stage runs again and writes what a fresh run writes.
TEST(StageCheckpoint, CheckpointOfAnOlderFormatRunsAgain) {
  std::map<std::string, Checkpoint> old = peg().run.checkpoints;
  old.at("precedence").document["format"] = "tandem.precedence/0";
  const PlanRun again = plan(peg().dir / "peg", "sequence", old);
  ASSERT_EQ(again.result.status, Status::Succeeded) << again.result.error;
  ASSERT_EQ(again.result.stages.size(), peg().run.result.stages.size());
  for (std::size_t k = 0; k < again.result.stages.size(); ++k) {
    const auto& stage = again.result.stages[k];
    EXPECT_EQ(stage.resumed, stage.name != "precedence" && stage.name != "load") << stage.name;
    EXPECT_EQ(stage.document.dump(), peg().run.result.stages[k].document.dump()) << stage.name;
  }
}

// Every checkpoint reader names its document and what is wrong with it.
TEST(StageCheckpoint, ReadersSayWhatIsWrong) {
  const PegRun& p = peg();
  ASSERT_EQ(p.run.result.status, Status::Succeeded) << p.run.result.error;
  const Context& context = *p.run.result.context;
  for (const char* name : {"precedence", "grasps", "sequence"}) {
    SCOPED_TRACE(name);
    const Stage& stage = *Registry::instance().find(name);
    const nlohmann::json good = p.run.checkpoints.at(name).document;
    const std::string what = std::string(name) + " checkpoint: ";
    auto error_of = [&](const nlohmann::json& doc) {
      try {
        stage.from_json(doc, context);
      } catch (const InputError& e) {
        return std::string(e.what());
      }
      return std::string("accepted");
    };
    EXPECT_EQ(error_of(good), "accepted");
    nlohmann::json doc = good;
    doc["format"] = "tandem.nope/1";
    EXPECT_EQ(error_of(doc), what + "expected format tandem." + name + "/1, got \"tandem.nope/1\"");
    doc = good;
    doc.erase("format");
    EXPECT_EQ(error_of(doc), what + "expected format tandem." + name + "/1, got no format field");
    doc = good;
    doc["status"] = "maybe";
    EXPECT_EQ(error_of(doc), what + "expected status succeeded, infeasible, failed or cancelled, got \"maybe\"");
    doc = good;
    doc.erase("counters");
    EXPECT_THAT(error_of(doc), HasSubstr(what + "malformed document ("));
    EXPECT_THAT(error_of(doc), HasSubstr("counters"));
  }
}

TEST(StageCheckpoint, GraspReaderRefusesAGhostPartAndABadPose) {
  const PegRun& p = peg();
  const Context& context = *p.run.result.context;
  const Stage& grasps = *Registry::instance().find("grasps");
  nlohmann::json doc = p.run.checkpoints.at("grasps").document;
  doc["parts"][0]["id"] = "ghost";
  try {
    grasps.from_json(doc, context);
    FAIL() << "a ghost part was accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "grasps checkpoint: parts names part 'ghost', which is not in the assembly");
  }
  doc = p.run.checkpoints.at("grasps").document;
  doc["parts"][0]["move"][0]["poses"][0]["position"] = {1.0, 2.0};
  try {
    grasps.from_json(doc, context);
    FAIL() << "a two-element position was accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "grasps checkpoint position: expected a point [x, y, z], got [1.0,2.0]");
  }
}

TEST(StageOptions, EachStageReadsItsOwnSettingsAndTheJobSeed) {
  StageOptions options;
  GraspOptions few;
  few.max_grasps = 12;  // below the default, and enough for the block to keep a usable pair
  few.seed = 999;  // replaced by the job's seed
  options.set(few);
  const PlanRun a = plan(peg().dir / "peg", "grasps", {}, 3, options);
  ASSERT_EQ(a.result.status, Status::Succeeded) << a.result.error;
  for (const auto& part : a.result.get<GraspResult>("grasps")->parts) {
    EXPECT_LE(part.move.size(), 12u) << part.id;
    EXPECT_LE(part.hold.size(), 12u) << part.id;
  }
  few.seed = 3;
  options.set(few);
  const PlanRun b = plan(peg().dir / "peg", "grasps", {}, 3, options);
  EXPECT_EQ(a.checkpoints.at("grasps").document, b.checkpoints.at("grasps").document)
      << "the stage's own seed field does not matter: the job's seed does";
}

TEST(ExtensionStage, RunsWithCheckpointFilesAndSummaryWithoutPipelineEdits) {
  TempDir out;
  const PlanRun run = plan(peg().dir / "peg", "mock_total", {}, 5);
  ASSERT_EQ(run.result.status, Status::Succeeded) << run.result.error;
  ASSERT_NE(run.result.get<MockResult>("mock"), nullptr);
  const MockResult& mock = *run.result.get<MockResult>("mock");
  EXPECT_EQ(mock.scaled.size(), 2u) << "one entry per part of the precedence result";
  EXPECT_GE(mock.factor, 1.0);
  EXPECT_EQ(run.result.get<GraspResult>("grasps"), nullptr) << "mock needs precedence only";
  write_artifacts(run.result, out.path());
  EXPECT_TRUE(std::filesystem::exists(out / "mock.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "mock_total.json"));
  EXPECT_THAT(read_text(out / "mock" / "parts.txt"), HasSubstr("peg "));
  const auto summaries = read_summaries(out.path());
  ASSERT_EQ(summaries.size(), 3u);
  EXPECT_EQ(summaries[1].first, "mock");
  EXPECT_THAT(summaries[1].second.text, HasSubstr("mock: 2 parts scaled by"));
  // Resumed from both checkpoints, the run reproduces the documents, and another seed changes them.
  const PlanRun resumed = plan(peg().dir / "peg", "mock_total", run.checkpoints, 5);
  EXPECT_TRUE(resumed.result.stage("mock")->resumed);
  EXPECT_DOUBLE_EQ(*resumed.result.get<double>("mock_total"), *run.result.get<double>("mock_total"));
  EXPECT_NE(plan(peg().dir / "peg", "mock", {}, 6).checkpoints.at("mock").document,
            run.checkpoints.at("mock").document);
}
