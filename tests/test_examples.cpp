// The built-in example assemblies: they load through the same validation as any user input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tandem/fixture/export.h"
#include "tandem/planner/error.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/examples.h"
#include "test_helpers.h"

using namespace tandem::planner;
using ::testing::HasSubstr;

class ExampleAssembly : public ::testing::TestWithParam<std::pair<std::string, std::size_t>> {};

TEST_P(ExampleAssembly, WritesAValidAssemblyInMillimetres) {
  const auto [name, parts] = GetParam();
  tandem::test::TempDir dir;
  tandem::fixture::write_example(make_example(name), dir.path());
  SerialExecutor ex;
  CancelToken cancel;
  const Assembly a = load_assembly(dir.path(), {}, ex, cancel);
  EXPECT_EQ(a.parts.size(), parts);
  EXPECT_EQ(a.unit, LengthUnit::Millimetre);
  EXPECT_EQ(a.unit_source, "assembly.json");
  EXPECT_TRUE(a.warnings.empty()) << a.warnings.front();
  double min_z = 1e9;
  for (const auto& p : a.parts) {
    EXPECT_TRUE(compute_topology(p.mesh).closed()) << p.id;
    min_z = std::min(min_z, p.stats.aabb.min.z());
  }
  EXPECT_EQ(min_z, 0.0) << "the assembly stands on the table";
  // Every part touches another one (parts resting in holes, on the plate, in pockets): nothing floats.
  for (const auto& p : a.parts) {
    bool touches = false;
    for (const auto& c : a.contacts) touches |= c.a == p.id || c.b == p.id;
    EXPECT_TRUE(touches) << p.id;
  }
}

INSTANTIATE_TEST_SUITE_P(Builtin, ExampleAssembly,
                         ::testing::Values(std::pair{"peg", std::size_t{2}}, std::pair{"bracket", std::size_t{4}},
                                           std::pair{"stool", std::size_t{6}}, std::pair{"clips", std::size_t{7}}),
                         [](const auto& info) { return info.param.first; });

// An example is the same bytes whichever process writes it. The clips base is a CGAL union, whose output order
// followed the heap layout: this test binary once wrote other bytes than `tandem example clips`, and the two planned
// differently.
TEST_P(ExampleAssembly, SameBytesHereAsFromTheCli) {
  const auto [name, parts] = GetParam();
  tandem::test::TempDir dir;
  tandem::fixture::write_example(make_example(name), dir / "here");
  const auto run = tandem::test::run_tandem("example " + name + " --out " + (dir / "cli").string());
  ASSERT_EQ(run.code, 0) << run.output;
  std::size_t files = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir / "here")) {
    ++files;
    EXPECT_EQ(tandem::test::read_text(f.path()), tandem::test::read_text(dir / "cli" / f.path().filename()))
        << f.path().filename();
  }
  EXPECT_EQ(files, parts + 1);  // the meshes and assembly.json
}

TEST(ExampleAssembly, WrittenAsBinaryStlLoadsTheSame) {
  tandem::test::TempDir dir;
  const Example ex = make_example("bracket");
  tandem::fixture::write_example(ex, dir.path(), tandem::fixture::MeshFormat::StlBinary);
  ASSERT_TRUE(std::filesystem::exists(dir / "pin_a.stl"));
  SerialExecutor exec;
  CancelToken cancel;
  const Assembly a = load_assembly(dir.path(), {}, exec, cancel);
  ASSERT_EQ(a.parts.size(), ex.parts.size());
  for (const auto& p : ex.parts) {
    const double v = compute_stats(p.mesh).volume;
    EXPECT_NEAR(a.find(p.id)->stats.volume, v, 1e-6 * v) << p.id;
  }
}

TEST(ExampleAssembly, PegFitsItsHoleWithClearance) {
  const Example ex = make_example("peg");
  const MeshStats block = compute_stats(ex.parts[0].mesh), peg = compute_stats(ex.parts[1].mesh);
  EXPECT_NEAR(block.volume, (60.0 * 60 * 40 - 20.4 * 20.4 * 30) * 1e-9, 1e-12);
  EXPECT_NEAR(peg.volume, 20.0 * 20 * 50 * 1e-9, 1e-12);
  EXPECT_NEAR(peg.aabb.min.z(), 0.010, 1e-12);  // resting on the hole bottom
}

TEST(ExampleAssembly, UnknownNameListsTheKnownOnes) {
  try {
    make_example("chair");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown example 'chair', expected one of: peg, bracket, stool, clips"));
  }
}
