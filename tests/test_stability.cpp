// Sub-assembly stability in Simbody (compliant contact on part meshes, table half-space, held parts fixed) and the
// verification.json document.
#include <gtest/gtest.h>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/sim/stability.h"
#include "tandem/sim/verification.h"

using namespace tandem::planner;
using namespace tandem::sim;

namespace {

constexpr double kSide = 0.03;

Part block(const std::string& id, const Eigen::Vector3d& lo, const Eigen::Vector3d& size) {
  Part p;
  p.id = id;
  p.mesh = rectilinear_solid({{lo, lo + size}});
  p.stats = compute_stats(p.mesh);
  return p;
}

Part cube(const std::string& id) { return block(id, Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(kSide)); }

// Contact points 4 mm apart: plenty for flat cube faces, and a fraction of the cost of the default 1.5 mm.
StabilityOptions coarse() {
  StabilityOptions o;
  o.sample_spacing = 0.004;
  return o;
}

const PartStability& find(const StabilityReport& r, const std::string& id) {
  for (const auto& p : r.parts)
    if (p.id == id) return p;
  throw std::runtime_error("no part " + id);
}

}  // namespace

TEST(SimStability, BlockRestingFlatOnTheTablePasses) {
  const Part c = cube("block");
  CancelToken cancel;
  const StabilityReport r = simulate_stability({{&c, Eigen::Isometry3d::Identity(), false}}, 0.0, {}, cancel);
  EXPECT_TRUE(r.stable) << r.reason;
  ASSERT_EQ(r.parts.size(), 1u);
  const PartStability& p = r.parts[0];
  EXPECT_EQ(p.failed, StabilityBound::None);
  EXPECT_LT(p.settle_distance, 2e-4);  // it settles by the contact's compliance, far below the 3 mm bound
  EXPECT_LT(p.settle_rotation, 0.1 * M_PI / 180);
  EXPECT_LT(p.drift_distance, 1e-5);
  // It comes to rest within a tenth of a second; the window ends 0.25 s later, drift measured.
  EXPECT_TRUE(r.at_rest);
  EXPECT_GT(p.rest_time, 0.0);
  EXPECT_LT(p.rest_time, 0.2);
  EXPECT_NEAR(r.simulated, p.rest_time + 0.25, 0.011);
  EXPECT_GT(r.steps, 0u);
  // Watched for the whole second instead, it stays where it came to rest.
  StabilityOptions whole;
  whole.drift_time = 1.0;
  const StabilityReport full = simulate_stability({{&c, Eigen::Isometry3d::Identity(), false}}, 0.0, whole, cancel);
  EXPECT_TRUE(full.stable) << full.reason;
  EXPECT_NEAR(full.simulated, 1.0, 1e-12);
  EXPECT_EQ(full.parts[0].settle_distance, p.settle_distance);
  EXPECT_LT(full.parts[0].drift_distance, 3e-5);
  EXPECT_LT(full.parts[0].drift_rotation, 0.01 * M_PI / 180);
}

// Standing on an edge, tilted 40° (its centre of mass 5° past the edge): it topples onto a face, comes to rest there
// and fails "settle", named.
TEST(SimStability, BlockOnAnEdgeFallsAndIsNamed) {
  const Part c = cube("tipping");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(-40 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Part other = block("other", Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d::Constant(kSide));
  CancelToken cancel;
  const StabilityReport r =
      simulate_stability({{&other, Eigen::Isometry3d::Identity(), false}, {&c, pose, false}}, 0.0, {}, cancel);
  EXPECT_FALSE(r.stable);
  EXPECT_NE(r.reason.find("part 'tipping' settles"), std::string::npos) << r.reason;
  EXPECT_EQ(r.reason.find("'other'"), std::string::npos) << r.reason;
  EXPECT_EQ(find(r, "tipping").failed, StabilityBound::Settle);
  EXPECT_GT(find(r, "tipping").settle_rotation, 30 * M_PI / 180);
  EXPECT_EQ(find(r, "other").failed, StabilityBound::None);
  // The run stops once the verdict is decided, at the tipped block's first rest.
  EXPECT_NEAR(r.simulated, find(r, "tipping").rest_time, 1e-9);
}

// A block on a block on the table is stable; take the lower one away and the upper one drops 3 cm to the table,
// comes to rest there and fails "settle", named.
TEST(SimStability, PartWhoseSupportIsRemovedFalls) {
  const Part lower = cube("lower");
  const Part upper = block("upper", Eigen::Vector3d(0, 0, kSide), Eigen::Vector3d::Constant(kSide));
  CancelToken cancel;
  const StabilityReport stacked = simulate_stability(
      {{&lower, Eigen::Isometry3d::Identity(), false}, {&upper, Eigen::Isometry3d::Identity(), false}}, 0.0, coarse(),
      cancel);
  EXPECT_TRUE(stacked.stable) << stacked.reason;
  const StabilityReport removed = simulate_stability({{&upper, Eigen::Isometry3d::Identity(), false}}, 0.0, {}, cancel);
  EXPECT_FALSE(removed.stable);
  EXPECT_NE(removed.reason.find("part 'upper' settles"), std::string::npos) << removed.reason;
  EXPECT_EQ(find(removed, "upper").failed, StabilityBound::Settle);
  EXPECT_NEAR(find(removed, "upper").settle_distance, kSide, 1e-3);
}

// A wheel on a square shaft with 0.25 mm clearance per side, placed centred as an assembly places it: it sags onto
// the shaft by the clearance, comes to rest and passes, its settle the geometric sag.
TEST(SimStability, WheelSaggingInItsShaftClearanceSettles) {
  const double half = 0.004, gap = 2.5e-4;
  const Part shaft = block("shaft", Eigen::Vector3d(-0.03, -half, 0.05 - half), Eigen::Vector3d(0.06, 2 * half, 2 * half));
  Part wheel;
  wheel.id = "wheel";
  const Eigen::Vector3d hole(half + gap, half + gap, 0.05);
  wheel.mesh = rectilinear_solid({{Eigen::Vector3d(0.0, -0.02, 0.03), Eigen::Vector3d(0.01, 0.02, 0.07)}},
                                 {{Eigen::Vector3d(-0.001, -hole.x(), 0.05 - hole.y()),
                                   Eigen::Vector3d(0.011, hole.x(), 0.05 + hole.y())}});
  wheel.stats = compute_stats(wheel.mesh);
  CancelToken cancel;
  const StabilityReport r = simulate_stability(
      {{&shaft, Eigen::Isometry3d::Identity(), true}, {&wheel, Eigen::Isometry3d::Identity(), false}}, 0.0, coarse(),
      cancel);
  EXPECT_TRUE(r.stable) << r.reason;
  const PartStability& w = find(r, "wheel");
  EXPECT_GE(w.rest_time, 0.0);
  EXPECT_NEAR(w.settle_distance, gap, 5e-5);
  EXPECT_LT(w.settle_rotation, 0.5 * M_PI / 180);
  EXPECT_LT(w.drift_distance, 1e-4);
  // With a settle bound tighter than the sag the same wheel fails "settle".
  StabilityOptions tight = coarse();
  tight.settle_distance = 1e-4;
  const StabilityReport strict = simulate_stability(
      {{&shaft, Eigen::Isometry3d::Identity(), true}, {&wheel, Eigen::Isometry3d::Identity(), false}}, 0.0, tight,
      cancel);
  EXPECT_EQ(find(strict, "wheel").failed, StabilityBound::Settle) << strict.reason;
}

// A block on a held incline of 35°, steeper than its friction allows (μ 0.5: 26.6°): it slides off and fails, named.
// On 15° friction holds it: it rests without creeping (regularised friction would let it creep 2.7 mm/s).
TEST(SimStability, BlockOnASteepInclineSlidesAndFails) {
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Eigen::Vector3d(0, 0, 0.06);
  const auto incline = [&](double deg) {
    return up * Eigen::Isometry3d(Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitY()));
  };
  const Part ramp = block("ramp", Eigen::Vector3d(-0.03, -0.03, -0.01), Eigen::Vector3d(0.06, 0.06, 0.01));
  const Part slider = block("slider", Eigen::Vector3d(-0.01, -0.01, 0.0), Eigen::Vector3d::Constant(0.02));
  CancelToken cancel;
  const StabilityReport gentle =
      simulate_stability({{&ramp, incline(15), true}, {&slider, incline(15), false}}, 0.0, coarse(), cancel);
  EXPECT_TRUE(gentle.stable) << gentle.reason;
  EXPECT_LT(find(gentle, "slider").drift_distance, 2e-5);
  const StabilityReport r =
      simulate_stability({{&ramp, incline(35), true}, {&slider, incline(35), false}}, 0.0, coarse(), cancel);
  EXPECT_FALSE(r.stable);
  EXPECT_NE(r.reason.find("part 'slider'"), std::string::npos) << r.reason;
  const StabilityBound failed = find(r, "slider").failed;
  EXPECT_TRUE(failed == StabilityBound::Settle || failed == StabilityBound::Drift || failed == StabilityBound::Rest)
      << to_string(failed);
  std::printf("steep incline: %s\n", r.reason.c_str());
}

// Simbody's own elastic-foundation contact (the slow, mesh-exact model) gives the same verdicts on the table.
TEST(SimStability, SimbodyMeshContactAgreesOnTheTable) {
  StabilityOptions mesh;
  mesh.model = ContactModel::Mesh;
  const Part c = cube("block");
  const Part high = block("high", Eigen::Vector3d(0, 0, 0.02), Eigen::Vector3d::Constant(kSide));
  CancelToken cancel;
  const StabilityReport flat = simulate_stability({{&c, Eigen::Isometry3d::Identity(), false}}, 0.0, mesh, cancel);
  EXPECT_TRUE(flat.stable) << flat.reason;
  const StabilityReport falls = simulate_stability({{&high, Eigen::Isometry3d::Identity(), false}}, 0.0, mesh, cancel);
  EXPECT_FALSE(falls.stable);
  EXPECT_NE(falls.reason.find("part 'high'"), std::string::npos) << falls.reason;
}

// Meshes that overlap where the real parts touch (tessellated curved faces) are not pushed apart: a block sunk 1.2 mm
// into the held block under it stays where it is, instead of being shot out by the penalty force.
TEST(SimStability, StartingOverlapIsNotPushedApart) {
  const Part lower = cube("lower");
  const Part upper = block("upper", Eigen::Vector3d(0.005, 0.005, kSide - 0.0012), Eigen::Vector3d::Constant(0.02));
  CancelToken cancel;
  const StabilityReport r = simulate_stability(
      {{&lower, Eigen::Isometry3d::Identity(), true}, {&upper, Eigen::Isometry3d::Identity(), false}}, 0.0, coarse(),
      cancel);
  EXPECT_TRUE(r.stable) << r.reason;
  EXPECT_TRUE(r.at_rest);
  EXPECT_LT(find(r, "upper").settle_distance, 1e-4);
}

TEST(SimStability, HeldPartsAreFixed) {
  const Part post = block("post", Eigen::Vector3d(0, 0, 0.05), Eigen::Vector3d(0.02, 0.02, 0.02));
  CancelToken cancel;
  const StabilityReport held = simulate_stability({{&post, Eigen::Isometry3d::Identity(), true}}, 0.0, {}, cancel);
  EXPECT_TRUE(held.stable);
  EXPECT_EQ(held.parts[0].settle_distance, 0.0);
  const StabilityReport loose = simulate_stability({{&post, Eigen::Isometry3d::Identity(), false}}, 0.0, {}, cancel);
  EXPECT_FALSE(loose.stable);
}

TEST(SimStability, VerdictsAreDeterministicForOneAndTwoWorkers) {
  const Part a = cube("a");
  const Part b = block("b", Eigen::Vector3d(0.005, 0.005, kSide), Eigen::Vector3d(0.02, 0.02, 0.02));
  Eigen::Isometry3d tilt = Eigen::Isometry3d::Identity();
  tilt.linear() = Eigen::AngleAxisd(-40 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const std::vector<std::vector<PlacedPart>> subs{
      {{&a, Eigen::Isometry3d::Identity(), false}, {&b, Eigen::Isometry3d::Identity(), false}},
      {{&a, tilt, false}},
      {{&b, Eigen::Isometry3d::Identity(), false}}};
  CancelToken cancel;
  SerialExecutor one;
  ThreadPoolExecutor two(2);
  StabilityOptions o = coarse();
  o.duration = 0.3;  // long enough for the unsupported block to reach the table and the tilted one to tip
  const auto r1 = verify_stability(subs, 0.0, o, one, cancel);
  const auto r2 = verify_stability(subs, 0.0, o, two, cancel);
  const auto r3 = verify_stability(subs, 0.0, o, two, cancel);
  ASSERT_EQ(r1.size(), 3u);
  const Verification v1{{}, r1}, v2{{}, r2}, v3{{}, r3};
  EXPECT_EQ(verification_json(v1).dump(), verification_json(v2).dump());
  EXPECT_EQ(verification_json(v2).dump(), verification_json(v3).dump());
  EXPECT_TRUE(r1[0].stable) << r1[0].reason;
  EXPECT_FALSE(r1[1].stable);
  EXPECT_FALSE(r1[2].stable);
}

// The sub-assembly after each sequence step: the first hold part, then every moved part so far; the step's hold
// part is the fixed one.
TEST(SimStability, SequenceSubassembliesGrowInAssemblyOrder) {
  Assembly asm_;
  asm_.parts = {cube("a"), block("b", Eigen::Vector3d(0, 0, kSide), Eigen::Vector3d::Constant(kSide)),
                block("c", Eigen::Vector3d(0, 0, 2 * kSide), Eigen::Vector3d::Constant(kSide))};
  SequenceResult seq;
  seq.steps = {{"b", "a", 0, 0}, {"c", "b", 0, 0}};
  const Workcell w = load_workcell("panda");
  const auto subs = sequence_subassemblies(asm_, seq, w);
  ASSERT_EQ(subs.size(), 2u);
  ASSERT_EQ(subs[0].size(), 2u);
  ASSERT_EQ(subs[1].size(), 3u);
  EXPECT_EQ(subs[0][0].part->id, "a");
  EXPECT_TRUE(subs[0][0].fixed);
  EXPECT_FALSE(subs[0][1].fixed);
  EXPECT_TRUE(subs[1][1].fixed);  // b is held in step 1
  EXPECT_FALSE(subs[1][0].fixed);
  EXPECT_NEAR((subs[1][2].pose.translation() - w.assembly_centre).norm(), 0, 1e-15);
  seq.steps[1].move_part = "zz";
  EXPECT_THROW(sequence_subassemblies(asm_, seq, w), InputError);
}

namespace {
Verification sample_verification() {
  Verification v;
  TaskReport t;
  t.index = 0;
  t.arm = "move";
  t.kind = "transfer";
  t.pass = true;
  t.duration = 4.36;
  t.samples = 437;
  t.payload_kg = 0.7637500000000001;
  t.max_tracking_error = 1.0453e-9;
  t.tracking_joint = 3;
  t.tracking_time = 2.11;
  t.max_torque_ratio = 0.2577;
  t.torque_joint = 1;
  t.max_velocity_ratio = 0.397;
  t.velocity_joint = 0;
  t.scene_checked = 437;
  v.tasks.push_back(t);
  t.index = 1;
  t.pass = false;
  t.reason = "torque: panda_joint2 needs 6.4 x its 87 N·m limit at t = 0.300 s";
  t.reason += "; collision: move arm link panda_link6 and part '3' at t = 0.310 s (4 of 437 simulated configurations "
              "in contact)";
  t.contacts_outside_windows = 4;
  t.first_contact = "move arm link panda_link6 and part '3'";
  t.first_contact_time = 0.31;
  t.velocity_joint = -1;
  v.tasks.push_back(t);
  StabilityReport s;
  s.stable = false;
  s.reason = "part 'b' settles 30 mm and 0 deg from its planned pose at 0.2 s (bounds 3 mm, 5 deg)";
  PartStability held, fell;
  held.id = "a";
  held.fixed = true;
  fell.id = "b";
  fell.settle_distance = 0.03;
  fell.settle_rotation = 1e-7;
  fell.rest_time = 0.2;
  fell.speed = 1e-5;
  fell.failed = StabilityBound::Settle;
  s.parts = {held, fell};
  s.simulated = 1.0;
  s.steps = 1234;
  v.steps.push_back(s);
  return v;
}
}  // namespace

TEST(SimVerification, DocumentRoundTripsExactly) {
  const Verification v = sample_verification();
  const nlohmann::json doc = verification_json(v);
  EXPECT_EQ(doc.at("format"), "tandem.verification/3");
  EXPECT_EQ(doc.at("verdict"), "fail");
  EXPECT_TRUE(doc.at("tasks")[0].at("first_contact").is_null());
  EXPECT_EQ(doc.at("tasks")[1].at("first_contact"), "move arm link panda_link6 and part '3'");
  EXPECT_EQ(doc.at("tasks")[1].at("contacts_outside_windows"), 4);
  EXPECT_TRUE(doc.at("tasks")[1].at("velocity_joint").is_null());
  EXPECT_EQ(doc.at("steps")[0].at("parts")[1].at("id"), "b");
  const Verification back = verification_from_json(nlohmann::json::parse(doc.dump()));
  EXPECT_EQ(verification_json(back).dump(), doc.dump());
  EXPECT_EQ(back.tasks[0].payload_kg, v.tasks[0].payload_kg);
  ASSERT_EQ(back.failures().size(), 2u);
  EXPECT_EQ(back.failures()[0].rfind("task 1 (move arm, transfer): torque", 0), 0u) << back.failures()[0];
  EXPECT_EQ(back.failures()[1].rfind("step 1: part 'b'", 0), 0u) << back.failures()[1];
}

TEST(SimVerification, MalformedDocumentsAreRefusedNamingTheField) {
  nlohmann::json doc = verification_json(sample_verification());
  auto message = [](const nlohmann::json& d) {
    try {
      verification_from_json(d);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  nlohmann::json bad = doc;
  bad["format"] = "tandem.verification/2";  // before the scene check: refused, not misread
  EXPECT_NE(message(bad).find("expected format tandem.verification/3"), std::string::npos) << message(bad);
  bad = doc;
  bad["tasks"][1].erase("max_torque_ratio");
  EXPECT_NE(message(bad).find("tasks[1]: field 'max_torque_ratio' missing"), std::string::npos) << message(bad);
  bad = doc;
  bad["steps"][0]["parts"][0]["fixed"] = "yes";
  EXPECT_NE(message(bad).find("steps[0].parts[0].fixed"), std::string::npos) << message(bad);
  bad = doc;
  bad["steps"][0]["parts"][1]["failed"] = "fell";
  EXPECT_NE(message(bad).find("steps[0].parts[1].failed: expected"), std::string::npos) << message(bad);
  bad = doc;
  bad["verdict"] = "pass";
  EXPECT_NE(message(bad).find("contradicts"), std::string::npos) << message(bad);
}
