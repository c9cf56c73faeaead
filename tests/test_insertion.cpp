// The insertion environment (docs/insertion.md): the distance field against exact distances, the contact physics on
// boxes, pegs and inclines, the path-centric frame and the action pipeline against hand-computed values, determinism,
// and `tandem evaluate` on generated plans.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "insertion_scenes.h"
#include "test_helpers.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/planner/geometry/solid.h"
#include "tandem/planner/random.h"
#include "tandem/sim/insertion.h"

using namespace tandem::planner;
using namespace tandem::sim;
using tandem::test::PegScene;

namespace {

constexpr double kG = 9.80665;

Box box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

// A block of `size` (m) as a rigid body with its origin at its centre of mass, density 1250 kg/m³.
RigidBody block_body(const Eigen::Vector3d& size, TriMesh* mesh_out = nullptr) {
  const TriMesh mesh = rectilinear_solid({{-0.5 * size, 0.5 * size}});
  const double m = 1250 * size.prod();
  const Eigen::Matrix3d inertia =
      m / 12 * Eigen::Vector3d(size.y() * size.y() + size.z() * size.z(), size.x() * size.x() + size.z() * size.z(),
                               size.x() * size.x() + size.y() * size.y())
                   .asDiagonal();
  if (mesh_out) *mesh_out = mesh;
  return make_body(cluster_points(sample_surface(mesh, {})), spatial_inertia(m, Eigen::Vector3d::Zero(), inertia), m);
}

ContactSettings gravity_settings(double friction) {
  ContactSettings s;
  s.gravity = Eigen::Vector3d(0, 0, -kG);
  s.ground = false;
  s.friction = friction;
  return s;
}

// The signed distance of p to an axis-aligned box (negative inside), exact.
double box_distance(const Box& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = (p - 0.5 * (b.min + b.max)).cwiseAbs() - 0.5 * (b.max - b.min);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

}  // namespace

TEST(Sdf, FineValuesMatchExactDistancesNearAHoledBlock) {
  // A block with a 10.5 mm square hole: flat faces, convex and concave edges and corners.
  const TriMesh mesh = rectilinear_solid({box(0, 0, 0, 0.04, 0.04, 0.03)}, {box(0.01475, 0.01475, 0.01, 0.02525, 0.02525, 0.031)});
  SerialExecutor serial;
  const SignedDistanceField field(mesh, {}, serial);
  const SolidQuery exact(mesh);
  SplitMix rng(7);
  int fine = 0;
  for (int i = 0; i < 4000; ++i) {
    // Points within 0.4 mm of a random surface point.
    const auto& f = mesh.faces[rng.below(mesh.faces.size())];
    double a = rng.uniform(), b = rng.uniform();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Eigen::Vector3d on = mesh.vertices[f[0]] + a * (mesh.vertices[f[1]] - mesh.vertices[f[0]]) +
                               b * (mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    const Eigen::Vector3d p = on + 4e-4 * Eigen::Vector3d(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    const double truth = (exact.inside(p) ? -1 : 1) * exact.distance(p);
    const SdfSample s = field.query(p);
    if (std::abs(truth) < 2.5e-4) {
      ASSERT_TRUE(s.fine) << "a point " << truth << " m from the surface is within the fine band";
    }
    if (!s.fine) {
      // Beyond the band the field gives a lower bound of the distance, with its sign.
      EXPECT_LE(std::abs(s.distance), std::abs(truth) + 1e-9);
      continue;
    }
    ++fine;
    // Trilinear interpolation of exact node values: exact on faces, rounded by up to a cell at edges.
    EXPECT_NEAR(s.distance, truth, 0.6 * SdfOptions{}.fine_cell) << "at " << p.transpose();
    if (std::abs(truth) > 0.6 * SdfOptions{}.fine_cell) {
      EXPECT_EQ(s.distance < 0, truth < 0) << "sign at " << p.transpose();
    }
  }
  EXPECT_GT(fine, 2000);
  // The coarse bound is a bound everywhere, also far away.
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(0.08 * rng.uniform() - 0.02, 0.08 * rng.uniform() - 0.02, 0.07 * rng.uniform() - 0.02);
    EXPECT_LE(field.lower_bound(p), exact.distance(p) + 1e-9) << "at " << p.transpose();
  }
}

TEST(InsertionPhysics, BlockReleasedAbovePlateComesToRestOnIt) {
  const Box plate = box(-0.03, -0.03, 0.0, 0.03, 0.03, 0.01);
  SerialExecutor serial;
  const SignedDistanceField field(rectilinear_solid({plate}), {}, serial);
  TriMesh block_mesh;
  const Eigen::Vector3d size(0.02, 0.02, 0.02);
  const RigidBody body = block_body(size, &block_mesh);
  BodyState state;
  state.position = Eigen::Vector3d(0.002, -0.001, 0.01 + 0.01 + 0.005);  // 5 mm above the plate
  const std::vector<StaticShape> shapes{{&field, Eigen::Isometry3d::Identity(), 0}};
  const ContactSettings settings = gravity_settings(0.75);
  ContactWorkspace ws;
  double deepest = 0;
  for (int k = 0; k < 240; ++k) {  // 2 s
    step_body(body, state, Vector6d::Zero(), shapes, settings, ws);
    for (const auto& p : body.surface.points)
      deepest = std::min(deepest, box_distance(plate, state.rotation * p + state.position));
  }
  EXPECT_LT(state.velocity.norm(), 1e-4);
  EXPECT_LT(state.angular_velocity.norm(), 1e-3);
  // Resting on the plate: its bottom face at the plate's top within 0.05 mm, never deeper in than that.
  EXPECT_NEAR(state.position.z() - 0.5 * size.z(), 0.01, 5e-5);
  EXPECT_GT(deepest, -5e-5);
  EXPECT_NEAR(state.position.x(), 0.002, 1e-4) << "it does not slide off";
}

TEST(InsertionPhysics, BlockOnAnInclineSlidesOnlyWhenSteeperThanItsFriction) {
  const double mu = 0.5;  // atan μ = 26.6°
  SerialExecutor serial;
  const Box slab = box(-0.1, -0.05, -0.01, 0.1, 0.05, 0.0);  // top face at z = 0
  const SignedDistanceField field(rectilinear_solid({slab}), {}, serial);
  const Eigen::Vector3d size(0.02, 0.02, 0.01);
  const RigidBody body = block_body(size);
  for (const double degrees : {18.0, 35.0}) {
    const Eigen::Matrix3d tilt = Eigen::AngleAxisd(degrees * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = tilt;
    const std::vector<StaticShape> shapes{{&field, pose, 0}};
    BodyState state;
    state.rotation = tilt;
    state.position = tilt * Eigen::Vector3d(0, 0, 0.5 * size.z() + 1e-5);
    const Eigen::Vector3d start = state.position;
    ContactWorkspace ws;
    for (int k = 0; k < 120; ++k) step_body(body, state, Vector6d::Zero(), shapes, gravity_settings(mu), ws);  // 1 s
    const double moved = (state.position - start).norm();
    if (degrees < 26.6) {
      EXPECT_LT(moved, 2e-4) << degrees << "°: it stays";
    } else {
      // Sliding with a = g (sin θ − μ cos θ) = 1.61 m/s²: 0.8 m in a second, but the slab is 10 cm long.
      EXPECT_GT(moved, 0.05) << degrees << "°: it slides";
    }
  }
}

namespace {

// Runs one open-loop episode of the peg scene, calling `each(env)` after every action but the last (whose
// observation is already the next episode's); returns the episode's latched success.
template <class Each>
bool open_loop_episode(const PegScene& s, Each&& each) {
  SerialExecutor serial;
  InsertionEnv env(s.scene, 1, 0);
  env.reset(serial);
  for (int k = 0;; ++k) {
    const InsertionBatch& b = env.step(nullptr, serial);
    if (b.done[0]) return b.success[0] != 0;
    each(env, k);
  }
}

}  // namespace

TEST(InsertionPhysics, AlignedPegSlidesToTheBottomOfItsClearanceHole) {
  const PegScene s(0.0);
  Eigen::Isometry3d last = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(open_loop_episode(s, [&](const InsertionEnv& env, int) { last = env.plug_pose(0); }));
  // At the bottom: the peg's lowest face on the hole's floor (z = 10 mm) and its corners inside the hole's walls
  // (0.25 mm per side), each within 0.05 mm.
  for (const Eigen::Vector3d& v : s.assembly.find("peg")->mesh.vertices) {
    const Eigen::Vector3d w = last * v;
    if (v.z() < 0.011) {
      EXPECT_NEAR(w.z(), 0.01, 5e-5);
    }
    EXPECT_LT(std::abs(w.x() - 0.02), 0.00525 + 5e-5) << w.transpose();
    EXPECT_LT(std::abs(w.y() - 0.02), 0.00525 + 5e-5) << w.transpose();
  }
  EXPECT_DOUBLE_EQ(s.scene->clearance(0), 0.00025) << "the per-side gap of the hole";
}

TEST(InsertionPhysics, PegTwoMillimetresOffStopsOnTheRim) {
  const PegScene s(0.002);
  double lowest = 1.0;
  EXPECT_FALSE(open_loop_episode(s, [&](const InsertionEnv& env, int) {
    lowest = std::min(lowest, env.plug_pose(0).translation().z());
  }));
  // Its bottom face rests on the block's top (20 mm above the goal), no deeper than 0.05 mm into it.
  EXPECT_GT(lowest, 0.02 - 5e-5);
  EXPECT_LT(lowest, 0.02 + 1e-4);
}

TEST(InsertionFrame, RoundTripsAndMapsTheInsertionOntoMinusZ) {
  SplitMix rng(3);
  std::vector<Eigen::Vector3d> directions{Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                          -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ()};
  for (int i = 0; i < 50; ++i)
    directions.push_back(Eigen::Vector3d(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1).normalized());
  for (const Eigen::Vector3d& d : directions) {
    const double length = 0.005 + 0.05 * rng.uniform();
    const Eigen::Vector3d start(0.1, -0.2, 0.3);
    const PathFrame f = PathFrame::make(start, start + length * d);
    EXPECT_NEAR((f.rotation * f.rotation.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    EXPECT_NEAR(f.rotation.determinant(), 1, 1e-12);
    // Every path looks 2 cm long along −z, the insertion along +z included (the reference leaves that one along +z).
    EXPECT_TRUE(f.to_frame(f.goal - f.start).isApprox(Eigen::Vector3d(0, 0, -0.02), 1e-12)) << d.transpose();
    const Eigen::Vector3d delta(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    EXPECT_TRUE(f.to_world(f.to_frame(delta)).isApprox(delta, 1e-12));
    EXPECT_TRUE(f.to_frame(f.to_world(delta)).isApprox(delta, 1e-12));
  }
  EXPECT_THROW(PathFrame::make(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), InputError);
}

TEST(InsertionFrame, ActionPipelineMatchesHandComputedValues) {
  // Insertion along −z over 2 cm: R = I, s = 1.
  const PathFrame down = PathFrame::make(Eigen::Vector3d(0, 0, 0.02), Eigen::Vector3d::Zero());
  const Eigen::Vector3d plug(0.001, 0, 0.01);
  // r = (−0.001, 0, −0.01), |S R r| = √(0.001² + 0.01²); the action clamped to (0.5, −1, 0.3).
  const double norm = std::sqrt(0.001 * 0.001 + 0.01 * 0.01);
  const Eigen::Vector3d expected = 0.005 * (Eigen::Vector3d(0.5, -1, 0.3) + Eigen::Vector3d(-0.001, 0, -0.01) / norm);
  EXPECT_TRUE(down.target_delta(Eigen::Vector3d(0.5, -2, 0.3), plug, 0.005, false).isApprox(expected, 1e-12));
  EXPECT_TRUE(down.target_delta(Eigen::Vector3d(0.5, -2, 0.3), plug, 0.005, true)
                  .isApprox(0.005 * Eigen::Vector3d(-0.001, 0, -0.01) / norm, 1e-12));

  // Insertion along +x over 4 cm: R is a quarter turn about +y (x → −z), s = 2.
  const PathFrame side = PathFrame::make(Eigen::Vector3d(-0.04, 0, 0), Eigen::Vector3d::Zero());
  Eigen::Matrix3d ry;
  ry << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  EXPECT_TRUE(side.rotation.isApprox(ry, 1e-12));
  EXPECT_NEAR(side.scale, 2.0, 1e-12);
  EXPECT_TRUE(side.to_frame(Eigen::Vector3d(0.01, 0.002, 0.003)).isApprox(Eigen::Vector3d(0.003, 0.002, -0.005), 1e-12));
  // Plug 1 cm short of the goal: r = (0.01, 0, 0), S R r = (0, 0, −0.005), so r̂ = (2, 0, 0). Action (1, 0, 0):
  // diag(1, 1, s)·a = (1, 0, 0), and Rᵀ takes it to (0, 0, 1).
  const Eigen::Vector3d d = side.target_delta(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-0.01, 0, 0), 0.005, false);
  EXPECT_TRUE(d.isApprox(Eigen::Vector3d(0.01, 0, 0.005), 1e-12)) << d.transpose();
  // Action (0, 0, 1) pushes along the axis by s: Rᵀ(0, 0, 2) = (−2, 0, 0), cancelling the residual exactly.
  EXPECT_LT(side.target_delta(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-0.01, 0, 0), 0.005, false).norm(), 1e-15);
}

TEST(InsertionEnv, SameSeedGivesTheSameEpisodeOnAnyExecutor) {
  InsertionSettings settings;
  PegScene s(0.0);
  // With socket noise (PegScene turns it off): rebuild with the reference's 3 mm.
  InsertionSettings noisy;
  SerialExecutor serial;
  auto scene = std::make_shared<const InsertionScene>(s.assembly, s.workcell, std::vector<InsertionTask>{s.task},
                                                      noisy, serial);
  ThreadPoolExecutor pool(2);
  InsertionEnv a(scene, 6, 42), b(scene, 6, 42), c(scene, 6, 43);
  a.reset(serial);
  b.reset(pool);
  c.reset(serial);
  std::vector<float> actions(18);
  SplitMix rng(1);
  bool differs = false;
  for (int k = 0; k < 40; ++k) {
    for (float& x : actions) x = static_cast<float>(2 * rng.uniform() - 1);
    const InsertionBatch& ba = a.step(actions.data(), serial);
    const InsertionBatch& bb = b.step(actions.data(), pool);
    const InsertionBatch& bc = c.step(actions.data(), serial);
    ASSERT_EQ(ba.observation, bb.observation) << "step " << k;
    ASSERT_EQ(ba.state, bb.state) << "step " << k;
    ASSERT_EQ(ba.reward, bb.reward) << "step " << k;
    differs = differs || ba.state != bc.state;
  }
  EXPECT_TRUE(differs) << "another seed displaces the socket otherwise";
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(a.socket_offset(i), b.socket_offset(i));
    EXPECT_LE(a.socket_offset(i).cwiseAbs().maxCoeff(), settings.socket_noise);
  }
}

TEST(InsertionEnv, ObservationHidesTheNoiseAndTheCriticSeesIt) {
  PegScene s(0.0);
  InsertionSettings noisy;
  SerialExecutor serial;
  auto scene = std::make_shared<const InsertionScene>(s.assembly, s.workcell, std::vector<InsertionTask>{s.task},
                                                      noisy, serial);
  InsertionEnv env(scene, 8, 5);
  const InsertionBatch& b = env.reset(serial);
  const PathFrame& f = s.task.frame;
  for (std::size_t i = 0; i < 8; ++i) {
    // At reset the plug is at the path's start: o = T(p_a − p_d) = (0, 0, −0.02) whatever the noise.
    EXPECT_NEAR(b.observation[3 * i + 2], -0.02, 1e-6);
    EXPECT_NEAR(b.observation[3 * i], 0.0, 1e-6);
    const Eigen::Vector3d real = f.to_frame(f.goal + env.socket_offset(i) - f.start);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.state[6 * i + 3 + k], real[k], 1e-6);
  }
}

TEST(InsertionEvaluate, CliEvaluatesThePlanOfTheGeneratedPeg) {
  tandem::test::TempDir tmp;
  const auto example = tandem::test::run_tandem("example peg --out " + (tmp / "peg").string());
  ASSERT_EQ(example.code, 0) << example.output;
  const auto plan = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " + (tmp / "out").string() +
                                          " --stages motion");
  ASSERT_EQ(plan.code, 0) << plan.output;
  const auto run = tandem::test::run_tandem("evaluate " + (tmp / "out").string() + " --trials 64 --seed 3");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("insertion, openloop:"), std::string::npos) << run.output;
  const nlohmann::json doc = tandem::test::read_json(tmp / "out" / "insertion.json");
  EXPECT_EQ(doc.at("format"), "tandem.insertion/1");
  ASSERT_EQ(doc.at("tasks").size(), 1u);
  EXPECT_EQ(doc.at("tasks")[0].at("plug"), "peg");
  EXPECT_NEAR(doc.at("tasks")[0].at("clearance_m").get<double>(), 2e-4, 2e-5) << "the example's 0.2 mm";
  const auto& e = doc.at("evaluations")[0];
  EXPECT_EQ(e.at("policy"), "openloop");
  EXPECT_EQ(e.at("trials"), 64);
  // 3 mm of lateral noise against 0.2 mm of clearance: open loop rarely gets in.
  EXPECT_LT(e.at("rate").get<double>(), 0.2);
  // The same command gives the same document.
  const auto again = tandem::test::run_tandem("evaluate " + (tmp / "out").string() + " --trials 64 --seed 3");
  ASSERT_EQ(again.code, 0);
  nlohmann::json second = tandem::test::read_json(tmp / "out" / "insertion.json");
  nlohmann::json first = doc;
  first["evaluations"][0].erase("seconds");
  second["evaluations"][0].erase("seconds");
  EXPECT_EQ(first, second);
  // A plan folder whose insertion.json predates the `policy` field (same format) still reads back.
  second.erase("policy");
  {
    std::ofstream f(tmp / "out" / "insertion.json");
    f << second.dump(2);
  }
  const auto older = tandem::test::run_tandem("evaluate " + (tmp / "out").string() + " --trials 16 --seed 3");
  EXPECT_EQ(older.code, 0) << older.output;
}

TEST(InsertionEvaluate, CliNamesTheProblemWithBadInput) {
  tandem::test::TempDir tmp;
  const auto missing = tandem::test::run_tandem("evaluate " + (tmp / "nothing").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.output.find("report.json: not found"), std::string::npos) << missing.output;
  const auto socket = tandem::test::run_tandem("evaluate " + (tmp / "nothing").string() + " --socket sideways");
  EXPECT_EQ(socket.code, 1);
  EXPECT_NE(socket.output.find("--socket: unknown socket mode 'sideways'"), std::string::npos) << socket.output;
}
