// STEP input: assemblies written by OpenCASCADE in the test (nothing committed) load as parts with their product
// names, placements and units, close exactly, and plan like the same geometry given as OBJ files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "service_helpers.h"
#include "step_builder.h"
#include "tandem/client/client.h"
#include "tandem/fixture/export.h"
#include "tandem/pipeline/pipeline.h"
#include "tandem/planner/error.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/examples.h"
#include "test_helpers.h"

using namespace tandem::planner;
using tandem::test::load_error;
using tandem::test::StepAssembly;
using tandem::test::TempDir;
using tandem::test::write_text;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

Assembly load(const fs::path& path, LoadOptions opt = {}) {
  SerialExecutor ex;
  CancelToken cancel;
  return load_assembly(path, opt, ex, cancel);
}

/// The peg example (pipeline/tandem example peg) as CAD would model it: a 60 mm block with a 20.4 mm square blind
/// hole from z = 10, and a 20 mm square peg standing in it on the hole bottom.
void write_square_peg(const fs::path& file, const std::string& unit = "MM") {
  StepAssembly s;
  const int block = s.box("block", {-30, -30, 0}, {30, 30, 40});
  s.cut_box(block, {-10.2, -10.2, 10}, {10.2, 10.2, 41});
  const int peg = s.box("peg", {-10, -10, 10}, {10, 10, 60});
  s.place(block);
  s.place(peg);
  s.write(file, unit);
}

/// A round peg (r = 5 mm) in a round blind hole (r = 5.2 mm) of a 40 mm block, resting on the hole bottom.
void write_round_peg(const fs::path& file) {
  StepAssembly s;
  const int block = s.box("Block (base)", {-20, -20, 0}, {20, 20, 20});
  s.cut_cylinder(block, {0, 0, 5}, 5.2, 16);
  const int peg = s.cylinder("round peg", {0, 0, 0}, 5, 30);
  s.place(block);
  s.place(peg, {0, 0, 5});
  s.write(file);
}

/// Disassembly order and directions of precedence.json, and the (move, hold) parts of each plan step.
struct PlanShape {
  std::vector<std::tuple<std::string, int, std::vector<long>>> parts;  // id, tier, direction rounded to 1e-6
  std::vector<std::pair<std::string, std::string>> edges;
  std::vector<std::pair<std::string, std::string>> steps;
};

PlanShape shape_of(const tandem::pipeline::PlanResult& r) {
  PlanShape s;
  const auto& prec = r.stage("precedence")->document;
  for (const auto& p : prec.at("parts")) {
    std::vector<long> dir;
    if (!p.at("direction").is_null())
      for (const auto& c : p.at("direction")) dir.push_back(std::lround(c.get<double>() * 1e6));
    s.parts.emplace_back(p.at("id").get<std::string>(), p.at("tier").get<int>(), dir);
  }
  for (const auto& e : prec.at("edges")) s.edges.emplace_back(e.at("before"), e.at("after"));
  for (const auto& st : r.stage("sequence")->document.at("steps"))
    s.steps.emplace_back(st.at("move_part"), st.at("hold_part"));
  return s;
}

tandem::pipeline::PlanResult plan(const fs::path& path, std::size_t workers = 2, LoadOptions load = {}) {
  tandem::pipeline::PlanOptions opt;
  opt.load = load;
  opt.until = "sequence";
  opt.seed = 11;
  ThreadPoolExecutor ex(workers);
  CancelToken cancel;
  NullProgress progress;
  return tandem::pipeline::run_plan(path, opt, ex, cancel, progress);
}

}  // namespace

TEST(StepInput, AssemblyFileGivesOnePartPerSolidWithProductNamesAndPlacements) {
  TempDir d;
  write_round_peg(d / "peg.step");
  const Assembly a = load(d / "peg.step");
  ASSERT_EQ(a.parts.size(), 2u);
  // Sanitised product names: runs of other characters become one '_'.
  EXPECT_EQ(a.parts[0].id, "Block_base");
  EXPECT_EQ(a.parts[1].id, "round_peg");
  EXPECT_EQ(a.parts[0].object, "Block (base)");
  EXPECT_EQ(a.parts[0].file_unit, "millimetre");
  EXPECT_EQ(a.unit_source, "STEP");
  ASSERT_TRUE(a.step);
  EXPECT_EQ(a.step->linear_deflection_m, StepOptions{}.linear_deflection_m);
  const Part& peg = a.parts[1];
  // The instance is placed 5 mm up: the solid spans z 5..35 mm, in metres.
  EXPECT_NEAR(peg.stats.aabb.min.z(), 0.005, 1e-9);
  EXPECT_NEAR(peg.stats.aabb.max.z(), 0.035, 1e-9);
  // Closed along the B-rep edges (the cylinder's seam and circles), outward, volume within the chord error.
  EXPECT_TRUE(compute_topology(peg.mesh).closed());
  const double exact = M_PI * 0.005 * 0.005 * 0.030;
  EXPECT_GT(peg.stats.volume, 0.0);
  EXPECT_NEAR(peg.stats.volume, exact, 0.01 * exact);
  EXPECT_TRUE(compute_topology(a.parts[0].mesh).closed());
  const double block = 0.04 * 0.04 * 0.02 - M_PI * 0.0052 * 0.0052 * 0.015;
  EXPECT_NEAR(a.parts[0].stats.volume, block, 0.01 * block);
  // Peg on the hole bottom: CAD contact, no interpenetration.
  ASSERT_EQ(a.contacts.size(), 1u);
  EXPECT_LT(a.contacts[0].penetration_m, LoadOptions{}.max_penetration_m);
  EXPECT_TRUE(a.warnings.empty()) << a.warnings.front();
}

TEST(StepInput, FinerDeflectionGivesMoreTrianglesAndASmallerVolumeError) {
  TempDir d;
  write_round_peg(d / "peg.step");
  LoadOptions coarse, fine;
  coarse.step.linear_deflection_m = 5e-4;
  fine.step.linear_deflection_m = 1e-5;
  fine.step.angular_deflection_rad = 0.1;
  const Part c = load(d / "peg.step", coarse).parts[1], f = load(d / "peg.step", fine).parts[1];
  EXPECT_GT(f.mesh.faces.size(), 2 * c.mesh.faces.size());
  const double exact = M_PI * 0.005 * 0.005 * 0.030;
  EXPECT_LT(std::abs(f.stats.volume - exact), std::abs(c.stats.volume - exact));
  // assembly.json sets the same (in its unit), so it travels to the daemon with the request.
  write_text(d / "assembly.json", R"({"linear_deflection": 0.01, "angular_deflection": 0.1})");
  EXPECT_EQ(load(d / "peg.step").parts[1].mesh.faces.size(), f.mesh.faces.size());
}

TEST(StepInput, UnitsComeFromTheFile) {
  TempDir d;
  for (const std::string unit : {"MM", "M", "INCH"}) {
    SCOPED_TRACE(unit);
    write_square_peg(d / unit / "peg.stp", unit);
    const Assembly a = load(d / unit / "peg.stp");
    ASSERT_EQ(a.parts.size(), 2u);
    // The 60 mm block is 0.06 m across whatever unit the file was written in.
    EXPECT_NEAR(a.find("block")->stats.aabb.extent().x(), 0.06, 1e-9);
    EXPECT_FALSE(a.find("block")->file_unit.empty());
  }
  EXPECT_EQ(load(d / "INCH" / "peg.stp").find("peg")->file_unit, "inch");
}

TEST(StepInput, UnitOptionIsRefusedForStep) {
  TempDir d;
  write_square_peg(d / "peg.step");
  LoadOptions opt;
  opt.unit = LengthUnit::Millimetre;
  const std::string msg = load_error(d / "peg.step", opt);
  EXPECT_THAT(msg, HasSubstr("--unit mm: peg.step is a STEP file, which declares its own length unit; drop --unit"));
  const auto cli = tandem::test::run_tandem("plan " + (d / "peg.step").string() + " --unit mm --stages load --out " +
                                            (d / "out").string());
  EXPECT_EQ(cli.code, 1);
  EXPECT_THAT(cli.output, HasSubstr("declares its own length unit"));
}

TEST(StepInput, FolderOfSinglePartFilesUsesTheStems) {
  TempDir d;
  StepAssembly block, peg;
  const int b = block.box("whatever the CAD called it", {-30, -30, 0}, {30, 30, 40});
  block.cut_box(b, {-10.2, -10.2, 10}, {10.2, 10.2, 41});
  block.place(b);
  block.write(d / "block.step");
  peg.place(peg.box("", {-10, -10, 10}, {10, 10, 60}));
  peg.write_unnamed(d / "peg.STP");
  const Assembly a = load(d.path());
  ASSERT_EQ(a.parts.size(), 2u);
  EXPECT_EQ(a.parts[0].id, "block");
  EXPECT_EQ(a.parts[1].id, "peg");
  EXPECT_NEAR(a.parts[1].stats.volume, 20e-3 * 20e-3 * 50e-3, 1e-12);
}

TEST(StepInput, RepeatedAndMissingNamesAreNumbered) {
  TempDir d;
  StepAssembly s;
  const int base = s.box("base", {-50, -10, 0}, {50, 10, 10});
  const int pin = s.cylinder("pin", {0, 0, 0}, 3, 20);          // one product, three instances
  const int other = s.box("pin_2", {40, -5, 10}, {45, 5, 20});  // already named like a numbered instance
  const int unnamed = s.box("", {-45, -5, 10}, {-40, 5, 20});
  s.place(base);
  for (double x : {-30.0, 0.0, 30.0}) s.place(pin, {x, 0, 10});
  s.place(other);
  s.place(unnamed);
  s.write(d / "a.step");
  const Assembly a = load(d / "a.step");
  std::vector<std::string> ids;
  for (const auto& p : a.parts) ids.push_back(p.id);
  // Sorted as strings; the unnamed solid (6th in file order) takes its index.
  EXPECT_EQ(ids, (std::vector<std::string>{"5", "base", "pin_1", "pin_2", "pin_3", "pin_4"}));
  EXPECT_NEAR(a.find("pin_1")->stats.aabb.min.x(), -0.033, 1e-9);
  EXPECT_NEAR(a.find("pin_4")->stats.aabb.min.x(), 0.027, 1e-9);
  EXPECT_NEAR(a.find("pin_2")->stats.aabb.min.x(), 0.040, 1e-9) << "the product named pin_2 keeps its name";
  // Written without XCAF names: every solid gets its index.
  s.write_unnamed(d / "b.step");
  EXPECT_EQ(load(d / "b.step").parts.front().id, "0");
}

TEST(StepInput, RotatedInstancesKeepTheirOrientationOutward) {
  TempDir d;
  StepAssembly s;
  const int bar = s.box("bar", {0, -5, 0}, {40, 5, 10});
  s.place(bar);
  s.place(bar, {0, 0, 10}, 90);  // the second bar across the first
  s.write(d / "x.step");
  const Assembly a = load(d / "x.step");
  ASSERT_EQ(a.parts.size(), 2u);
  EXPECT_NEAR(a.find("bar_2")->stats.aabb.extent().y(), 0.04, 1e-9);
  for (const auto& p : a.parts) EXPECT_NEAR(p.stats.volume, 40e-3 * 10e-3 * 10e-3, 1e-12) << p.id;
}

TEST(StepInput, BadStepFilesAreNamed) {
  TempDir d;
  write_text(d / "junk.step", "ISO-10303-21;\nHEADER;\nthis is not STEP\n");
  EXPECT_THAT(load_error(d / "junk.step"), HasSubstr("junk.step: unreadable STEP file"));
  write_text(d / "empty" / "e.stp", "");
  EXPECT_THAT(load_error(d / "empty"), HasSubstr("e.stp: the file is empty (0 bytes)"));
  write_text(d / "a.obj", "v 0 0 0\n");
  EXPECT_THAT(load_error(d / "a.obj"), HasSubstr("expected an assembly folder, got a file"));
}

TEST(StepInput, DuplicateIdsAcrossFilesAreRefused) {
  TempDir d;
  write_square_peg(d / "one.step");
  StepAssembly other;
  other.place(other.box("peg", {100, 0, 0}, {110, 10, 10}));
  other.place(other.box("nut", {120, 0, 0}, {130, 10, 10}));
  other.write(d / "two.step");
  EXPECT_THAT(load_error(d.path()), HasSubstr("duplicate part id 'peg': in one.step and two.step"));
}

// The acceptance test of issue #16: the same peg-in-hole geometry as STEP (OCCT's tessellation) and as OBJ files
// (tandem's own rectilinear mesh) plans the same precedence and the same sequence.
TEST(StepInput, StepPegAndObjPegPlanTheSame) {
  TempDir d;
  write_square_peg(d / "peg.step");
  tandem::fixture::write_example(make_example("peg"), d / "obj");
  const auto step = plan(d / "peg.step");
  const auto obj = plan(d / "obj");
  ASSERT_EQ(step.status, tandem::planner::Status::Succeeded) << step.error;
  ASSERT_EQ(obj.status, tandem::planner::Status::Succeeded) << obj.error;
  const PlanShape a = shape_of(step), b = shape_of(obj);
  EXPECT_EQ(a.parts, b.parts);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.steps, b.steps);
  ASSERT_EQ(a.parts.size(), 2u);
  EXPECT_EQ(std::get<2>(a.parts[1]), (std::vector<long>{0, 0, 1000000})) << "the peg leaves along +z";
  // Same volumes: the STEP boxes are exact.
  for (const auto& p : step.assembly()->parts)
    EXPECT_NEAR(p.stats.volume, obj.assembly()->find(p.id)->stats.volume, 1e-12) << p.id;
}

TEST(StepInput, LoadIsTheSameForOneAndTwoWorkers) {
  TempDir d;
  // Two files read in parallel: an assembly of two products, and one solid (named by its file's stem).
  write_round_peg(d / "a.step");
  StepAssembly one;
  one.place(one.box("ignored", {30, -10, 0}, {50, 10, 20}));
  one.write(d / "c.step");
  LoadOptions opt;
  SerialExecutor serial;
  ThreadPoolExecutor pool(2);
  CancelToken cancel;
  const Assembly x = load_assembly(d.path(), opt, serial, cancel), y = load_assembly(d.path(), opt, pool, cancel);
  ASSERT_EQ(x.parts.size(), 3u);
  EXPECT_EQ(x.parts[1].id, "c");
  for (std::size_t i = 0; i < x.parts.size(); ++i) {
    EXPECT_EQ(x.parts[i].id, y.parts[i].id);
    EXPECT_EQ(x.parts[i].mesh.vertices, y.parts[i].mesh.vertices) << x.parts[i].id;
    EXPECT_EQ(x.parts[i].mesh.faces, y.parts[i].mesh.faces) << x.parts[i].id;
  }
}

TEST(StepInput, CliPlansAStepFileEndToEnd) {
  TempDir d;
  write_round_peg(d / "peg.step");
  const auto run = tandem::test::run_tandem("plan " + (d / "peg.step").string() + " --out " + (d / "out").string());
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("round_peg"));
  EXPECT_THAT(run.output, HasSubstr("insert round_peg"));
  const auto report = tandem::test::read_json(d / "out" / "report.json");
  EXPECT_EQ(report["status"], "succeeded");
  EXPECT_EQ(report["input"]["unit_source"], "STEP");
  EXPECT_EQ(report["input"]["step"]["linear_deflection_m"], 5e-5);
  EXPECT_EQ(report["parts"][1]["object"], "round peg");
  EXPECT_EQ(report["parts"][1]["file_unit"], "millimetre");
  EXPECT_TRUE(fs::exists(d / "out" / "sequence.json"));
  // Every stage, through the motions and their verification.
  EXPECT_EQ(tandem::test::read_json(d / "out" / "motion.json")["status"], "succeeded");
  EXPECT_EQ(tandem::test::read_json(d / "out" / "verification.json")["verdict"], "pass");
}

TEST(StepInput, SubmitSendsTheStepFileAndItsSettings) {
  TempDir d;
  write_square_peg(d / "cad" / "peg.step");
  write_text(d / "cad" / "assembly.json", R"({"base_part": "block"})");
  tandem::client::SubmitOptions o;
  o.repair = true;
  const auto r = tandem::client::make_request(d / "cad" / "peg.step", o, "test");
  ASSERT_EQ(r.parts().size(), 1u);
  EXPECT_EQ(r.parts()[0].name(), "peg");
  EXPECT_EQ(r.parts()[0].format(), "step");
  EXPECT_EQ(r.parts()[0].declared_size(), fs::file_size(d / "cad" / "peg.step"));
  // --repair travels inside assembly.json, next to what the file already says.
  const auto settings = nlohmann::json::parse(r.assembly_json());
  EXPECT_EQ(settings["base_part"], "block");
  EXPECT_EQ(settings["repair"], true);
}

// Over DDS: tandemd accepts a STEP part (the same size limits as meshes) and plans it exactly like `tandem plan`;
// --repair reaches the daemon inside assembly.json.
TEST(IntakeService, StepFileSubmittedMatchesInProcessPlan) {
  TempDir d;
  write_round_peg(d / "cad" / "peg.step");
  tandem::test::expect_daemon_matches_plan(d / "cad" / "peg.step", "3", "--stages sequence");
}

TEST(IntakeService, RepairTravelsToTheDaemon) {
  TempDir d;
  // A STEP peg with a lid whose mesh lacks a face, in one folder.
  write_square_peg(d / "in" / "peg.step");
  TriMesh lid = rectilinear_solid({{Eigen::Vector3d(0.04, 0, 0), Eigen::Vector3d(0.05, 0.01, 0.01)}});
  lid.faces.resize(lid.faces.size() - 2);
  tandem::test::write_obj(d / "in" / "lid.obj", lid, 1e3);
  write_text(d / "in" / "assembly.json", R"({"unit": "mm"})");
  tandem::test::expect_daemon_matches_plan(d / "in", "1", "--repair --stages load");
  tandem::test::Daemon daemon(d / "data", tandem::test::test_domain());
  const auto strict = tandem::test::run_tandem("submit " + (d / "in").string() + " --stages load --wait --domain " +
                                               std::to_string(daemon.domain()));
  EXPECT_EQ(strict.code, 1);
  EXPECT_THAT(strict.output, HasSubstr("part 'lid': mesh is not closed"));
  EXPECT_THAT(strict.output, HasSubstr("--repair"));
}
