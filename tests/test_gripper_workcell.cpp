// Grippers (width ↔ ratio, offsets, geometry) against the SPEC 1.5 formulas evaluated here in centimetres, and
// workcell loading (SPEC 1.3 numbers in metres, errors, gripper ↔ EE mapping).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tandem/planner/collision/bodies.h"
#include "tandem/planner/error.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/examples.h"
#include "tandem/planner/geometry/solid.h"
#include "tandem/planner/paths.h"
#include "tandem/planner/robot/workcell.h"
#include "test_helpers.h"

using namespace tandem::planner;

namespace {

const double kPi = std::acos(-1.0);
const GripperType kAll[] = {GripperType::Panda, GripperType::Robotiq85, GripperType::Robotiq140};

// SPEC 1.5, centimetres in, centimetres out.
double spec_ratio_cm(GripperType t, double w) {
  switch (t) {
    case GripperType::Panda:
      return w / 8;
    case GripperType::Robotiq85:
      return 1 - (std::acos((w / 2 + 0.8 - 1.27) / 5.715) - 0.9208) / 0.8757;
    case GripperType::Robotiq140:
      return 1 - (std::acos((w / 2 + 0.325 + 2.3 - 1.7901 - 1.27) / 10) - 0.8680) / 0.8757;
  }
  return 0;
}
double spec_offset_cm(GripperType t, double r) {
  switch (t) {
    case GripperType::Panda:
      return 10.34 + 0.9;
    case GripperType::Robotiq85:
      return 3.5 + 5.715 * std::sin(0.9208 + 0.8757 * (1 - r)) + 6.93075 + 0.9;
    case GripperType::Robotiq140:
      return 1.5 + 3.8 + 10 * std::sin(0.8680 + 0.8757 * (1 - r)) + 5.4905 + 1.0;
  }
  return 0;
}

const GripperPiece& piece(const std::vector<GripperPiece>& pieces, const std::string& name) {
  for (const auto& p : pieces)
    if (p.name == name) return p;
  throw std::runtime_error("no piece " + name);
}

std::string error_of(const std::string& what) {
  try {
    load_workcell(what);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Sets an environment variable for one scope.
struct ScopedEnv {
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_.empty())
      unsetenv(name_);
    else
      setenv(name_, old_.c_str(), 1);
  }
  const char* name_;
  std::string old_;
};

void expect_vec(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol = 1e-12) {
  EXPECT_LT((got - want).norm(), tol) << "got " << got.transpose() << " want " << want.transpose();
}

}  // namespace

TEST(Gripper, MaxWidthsAndFeasibility) {
  EXPECT_DOUBLE_EQ(Gripper::make(GripperType::Panda).max_width(), 0.08);
  EXPECT_DOUBLE_EQ(Gripper::make(GripperType::Robotiq85).max_width(), 0.07857);
  EXPECT_DOUBLE_EQ(Gripper::make(GripperType::Robotiq140).max_width(), 0.144475);
  for (GripperType t : kAll) {
    const Gripper g = Gripper::make(t);
    EXPECT_TRUE(g.ratio_for_width(g.max_width()).has_value()) << g.name();
    EXPECT_FALSE(g.ratio_for_width(g.max_width() + 1e-6).has_value()) << g.name();
    EXPECT_FALSE(g.ratio_for_width(-1e-6).has_value()) << g.name();
  }
  EXPECT_DOUBLE_EQ(Gripper::make(GripperType::Panda).max_ratio(), 1.0);
  EXPECT_GT(Gripper::make(GripperType::Robotiq140).max_ratio(), 1.0);  // formulas of the reference: see gripper.h
}

TEST(Gripper, WidthRatioRoundTripMatchesSpecFormulas) {
  for (GripperType t : kAll) {
    const Gripper g = Gripper::make(t);
    for (int i = 0; i <= 50; ++i) {
      const double w = g.max_width() * i / 50;
      const auto r = g.ratio_for_width(w);
      ASSERT_TRUE(r) << g.name() << " w=" << w;
      EXPECT_NEAR(*r, spec_ratio_cm(t, w * 100), 1e-12) << g.name() << " w=" << w;
      EXPECT_NEAR(g.width_for_ratio(*r), w, 1e-12) << g.name() << " w=" << w;
    }
  }
}

TEST(Gripper, OffsetsAtClosedAndOpen) {
  for (GripperType t : kAll) {
    const Gripper g = Gripper::make(t);
    for (double r : {0.0, 1.0}) {
      EXPECT_NEAR(g.centre_offset(r), spec_offset_cm(t, r) / 100, 1e-14) << g.name() << " r=" << r;
      expect_vec(g.grasp_centre(r), Eigen::Vector3d(0, 0, spec_offset_cm(t, r) / 100));
    }
  }
  EXPECT_NEAR(Gripper::make(GripperType::Panda).centre_offset(0.3), 0.1124, 1e-15);
}

TEST(Gripper, BasisAndNames) {
  const Gripper p = Gripper::make(GripperType::Panda), r85 = Gripper::make(GripperType::Robotiq85),
                r140 = Gripper::make(GripperType::Robotiq140);
  expect_vec(p.base_dir(), Eigen::Vector3d(0, 0, -1));
  expect_vec(p.l2r(), Eigen::Vector3d(0, 1, 0));
  expect_vec(r85.l2r(), Eigen::Vector3d(-1, 0, 0));
  expect_vec(r140.l2r(), Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(p.finger_names()[0], "panda_leftfinger");
  EXPECT_EQ(r85.finger_names()[1], "right_inner_finger");
  EXPECT_EQ(r140.finger_names()[0], "left_pad");
  EXPECT_DOUBLE_EQ(kRetractOpenRatio, 0.1);
  EXPECT_DOUBLE_EQ(kOpenRatioRest, 0.5);
  EXPECT_DOUBLE_EQ(retract_ratio(p, 0.5), 0.6);
  EXPECT_DOUBLE_EQ(retract_ratio(p, 0.95), 1.0);
  EXPECT_EQ(parse_gripper_type("robotiq_140", "test"), GripperType::Robotiq140);
  EXPECT_THROW(parse_gripper_type("robotiq_2f", "test"), InputError);
}

// Inner faces at ±w/2 along l2r, fingertips at the grasp centre, every piece closed and outward oriented.
TEST(Gripper, GeometryFingerFacesAndClosedPieces) {
  for (GripperType t : kAll) {
    for (bool ft : {false, true}) {
      const Gripper g = Gripper::make(t, ft);
      for (double r : {0.2, 0.5, 1.0}) {
        const auto pieces = g.geometry(r);
        for (const auto& p : pieces) {
          EXPECT_TRUE(compute_topology(p.mesh).closed()) << g.name() << " " << p.name;
          EXPECT_GT(compute_stats(p.mesh).volume, 0) << g.name() << " " << p.name;
        }
        EXPECT_EQ(pieces.back().name == "ft_sensor", ft);
        const double half = 0.5 * g.width_for_ratio(r);
        for (int side = 0; side < 2; ++side) {
          const GripperPiece& f = piece(pieces, g.finger_names()[side]);
          EXPECT_EQ(f.kind, PieceKind::Finger);
          double inner = side == 0 ? 1e9 : -1e9, top = -1e9;
          for (const auto& v : f.mesh.vertices) {
            const double s = v.dot(g.l2r());
            inner = side == 0 ? std::min(inner, s) : std::max(inner, s);
            top = std::max(top, v.z());
          }
          EXPECT_NEAR(inner, side == 0 ? half : -half, 1e-12) << g.name() << " r=" << r << " side " << side;
          // Panda fingertips end 0.2 mm short of the grasp centre (11.22 vs 11.24 cm, SPEC 1.5).
          EXPECT_NEAR(top, g.centre_offset(r), t == GripperType::Panda ? 2.1e-4 : 1e-12) << g.name();
        }
      }
    }
  }
  // The built-in Panda hand spans SPEC 1.5's bounding box (x ±3.16, y −10.4..10.0, z −2.6..6.6 cm) within 3 mm, but
  // tapers: under ±1.75 cm thick at the finger end, not a box.
  const TriMesh hand = piece(Gripper::make(GripperType::Panda).geometry(0.5), "panda_hand").mesh;
  const Aabb box = compute_stats(hand).aabb;
  expect_vec(box.min, Eigen::Vector3d(-0.0316, -0.104, -0.026), 3e-3);
  expect_vec(box.max, Eigen::Vector3d(0.0316, 0.100, 0.066), 3e-3);
  double top_half = 0;
  for (const auto& v : hand.vertices)
    if (v.z() > 0.066) top_half = std::max(top_half, std::abs(v.x()));
  EXPECT_LT(top_half, 0.0175);
  EXPECT_THROW(Gripper::make(GripperType::Panda).geometry(1.1), std::invalid_argument);
}

// How far the convex mesh `outer` is from `inner`: the largest distance of an inner vertex outside outer's face
// planes (0 when outer encloses inner), and the largest distance of an outer vertex from inner's surface. For
// convex bodies the second is the one-sided Hausdorff distance (the distance to a convex set is convex, so its
// maximum over a polytope is at a vertex).
std::pair<double, double> enclosure(const TriMesh& outer, const TriMesh& inner) {
  double outside = 0, far = 0;
  for (const auto& f : outer.faces) {
    const Eigen::Vector3d& p0 = outer.vertices[f[0]];
    const Eigen::Vector3d n = (outer.vertices[f[1]] - p0).cross(outer.vertices[f[2]] - p0);
    if (n.norm() < 1e-18) continue;
    for (const auto& v : inner.vertices) outside = std::max(outside, n.normalized().dot(v - p0));
  }
  const SolidQuery solid(inner);
  for (const auto& v : outer.vertices) far = std::max(far, solid.distance(v));
  return {outside, far};
}

// The built-in hand and fingers (used without the shared assets) enclose the real Franka Hand collision meshes and
// stay within 3 mm of them everywhere, at every opening. The real finger pad reaches 0.13 mm past the jaw plane
// (the mesh starts at y = −0.013 cm), so enclosure is checked to 0.2 mm.
TEST(Gripper, BuiltinPandaHandEnclosesTheRealMeshesWithin3mm) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/collision/hand.obj");
  const auto dir = assets_dir() / "panda/collision";
  const TriMesh real_hand = read_mesh_file(dir / "hand.obj", 0.01);
  const TriMesh real_finger = read_mesh_file(dir / "finger.obj", 0.01);
  const Gripper g = Gripper::make(GripperType::Panda);
  for (double r : {0.0, 0.5, 1.0}) {
    const auto pieces = g.geometry(r);
    const auto [hand_out, hand_far] = enclosure(piece(pieces, "panda_hand").mesh, real_hand);
    EXPECT_LE(hand_out, 2e-4) << "a real hand vertex lies " << hand_out * 1e3 << " mm outside the built-in hand";
    EXPECT_LE(hand_far, 3e-3) << "the built-in hand reaches " << hand_far * 1e3 << " mm beyond the real one";
    for (int side = 0; side < 2; ++side) {
      TriMesh finger = real_finger;  // placed as the reference does: (0, ±4r, 5.84) cm, the right one mirrored in y
      const double s = side == 0 ? 1.0 : -1.0;
      for (auto& v : finger.vertices)
        v = Eigen::Vector3d(v.x(), s * v.y() + s * 0.5 * g.width_for_ratio(r), v.z() + 0.0584);
      if (side == 1) flip_faces(finger);
      const auto [out, far] = enclosure(piece(pieces, g.finger_names()[side]).mesh, finger);
      EXPECT_LE(out, 2e-4) << "r " << r << " side " << side << ": a real finger vertex lies " << out * 1e3
                           << " mm outside the built-in finger";
      EXPECT_LE(far, 3e-3) << "r " << r << " side " << side << ": the built-in finger reaches " << far * 1e3
                           << " mm beyond the real one";
    }
  }
}

TEST(Gripper, PandaMeshGeometryMirrorsTheRightFinger) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/collision/finger.obj");
  const Gripper g = Gripper::make(GripperType::Panda, false, assets_dir() / "panda/collision");
  const auto pieces = g.geometry(0.5);
  const auto& left = piece(pieces, "panda_leftfinger").mesh;
  const auto& right = piece(pieces, "panda_rightfinger").mesh;
  EXPECT_GT(compute_stats(right).volume, 0);  // mirrored and re-wound: still outward
  EXPECT_NEAR(compute_stats(right).volume, compute_stats(left).volume, 1e-15);
  const Aabb lb = compute_stats(left).aabb, rb = compute_stats(right).aabb;
  EXPECT_NEAR(lb.min.y(), 0.02, 2e-4);  // inner face at +w/2 (the mesh starts at y = −0.01 cm)
  EXPECT_NEAR(rb.max.y(), -0.02, 2e-4);
  EXPECT_NEAR(lb.max.z(), 0.0584 + 0.0538, 2e-4);
}

// SPEC 1.5: a buffer moves every vertex along its angle-weighted normal, so a box — here the Panda hand's SPEC
// bounding box, 6.3 × 20.4 × 9.2 cm — grows by buffer/√3 = 0.577 cm per side on every axis, however its faces are
// split into triangles (area weights grew it 0.80–0.94 cm, and differently for another triangulation).
TEST(Gripper, BufferGrowsABoxByBufferOverRoot3WhateverItsTriangulation) {
  const Eigen::Vector3d lo(-0.0316, -0.104, -0.026), hi(0.0316, 0.100, 0.066);
  std::vector<Eigen::Vector3d> corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  // The same eight corners triangulated two ways: CGAL's hull and the grid mesher.
  const std::vector<TriMesh> boxes{convex_hull(corners), rectilinear_solid({{lo, hi}})};
  for (const TriMesh& box : boxes) {
    const Aabb grown = compute_stats(collision::buffered_mesh(box, 0.01)).aabb;
    const double g = 0.01 / std::sqrt(3.0);
    expect_vec(grown.min, lo - Eigen::Vector3d::Constant(g), 1e-12);
    expect_vec(grown.max, hi + Eigen::Vector3d::Constant(g), 1e-12);
  }
}

TEST(Workcell, PandaMatchesSpecNumbers) {
  const Workcell w = load_workcell("panda");
  EXPECT_EQ(w.name, "panda");
  const Arm& m = w.move();
  const Arm& h = w.hold();
  EXPECT_EQ(m.robot->source(), "builtin:panda");
  EXPECT_EQ(m.robot, h.robot);  // one shared model
  expect_vec(m.base.translation(), Eigen::Vector3d(0.45, 0.20, 0));
  expect_vec(h.base.translation(), Eigen::Vector3d(-0.45, 0.20, 0));
  EXPECT_LT((m.base.linear() - Eigen::Matrix3d(Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ()))).norm(), 1e-15);
  expect_vec(w.assembly_centre, Eigen::Vector3d(0, -0.15, 0));
  EXPECT_DOUBLE_EQ(w.table_z, 0);
  EXPECT_DOUBLE_EQ(w.fixture_min_y, 0.10);
  const Aabb keep = w.fixture_keepout();
  expect_vec(keep.min, Eigen::Vector3d(-0.15, 0.10, 0));
  expect_vec(keep.max, Eigen::Vector3d(0.15, 0.60, 1.0));
  // SPEC 1.3: move [−55,−80,0]..[75,70,80], hold [−75,−80,0]..[55,70,80] cm.
  expect_vec(m.workspace.min, Eigen::Vector3d(-0.55, -0.80, 0));
  expect_vec(m.workspace.max, Eigen::Vector3d(0.75, 0.70, 0.80));
  expect_vec(h.workspace.min, Eigen::Vector3d(-0.75, -0.80, 0));
  expect_vec(h.workspace.max, Eigen::Vector3d(0.55, 0.70, 0.80));
  EXPECT_DOUBLE_EQ(w.buffers.finger, 0.0025);
  EXPECT_DOUBLE_EQ(w.buffers.hand, 0.01);
  EXPECT_DOUBLE_EQ(w.buffers.arm, 0.01);
  EXPECT_DOUBLE_EQ(w.buffers.part, 0.005);
  EXPECT_DOUBLE_EQ(w.buffers.ground, 0.01);
  EXPECT_DOUBLE_EQ(w.ground_safety, 0.002);
  EXPECT_EQ(m.gripper.type(), GripperType::Panda);
  EXPECT_FALSE(m.gripper.has_ft_sensor());
  EXPECT_DOUBLE_EQ(m.grasp_limits.reduced_limit, 0.1);
  EXPECT_DOUBLE_EQ(m.motion_limits.reduced_limit, 0.0);
  EXPECT_DOUBLE_EQ(joint_bounds(*m.robot, m.motion_limits).upper[0], 0.5);
  EXPECT_DOUBLE_EQ(joint_bounds(*h.robot, h.motion_limits).lower[0], -0.5);
  EXPECT_DOUBLE_EQ(joint_bounds(*h.robot, h.motion_limits).upper[0], 2.8973);
  Eigen::VectorXd rest(7);
  rest << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  EXPECT_LT((m.rest - rest).norm(), 1e-15);
}

// SPEC 1.4: at rest the gripper points down and its left-to-right axis is world −x; the mapping inverts exactly.
void check_rest_mapping(const Workcell& w) {
  for (const Arm* a : {&w.move(), &w.hold()}) {
    const Eigen::Isometry3d g = a->gripper_pose_at(a->rest);
    expect_vec(g.linear() * (-a->gripper.base_dir()), Eigen::Vector3d(0, 0, -1), 1e-12);
    expect_vec(g.linear() * a->gripper.l2r(), Eigen::Vector3d(-1, 0, 0), 1e-12);
    const Eigen::Isometry3d ee = a->robot->tip_pose(a->rest, a->base);
    expect_vec(g.translation(), ee.translation() + Eigen::Vector3d(0, 0, -a->gripper.ft_offset()), 1e-12);
    const Eigen::Isometry3d back = a->ee_pose(g);
    EXPECT_LT((back.matrix() - ee.matrix()).norm(), 1e-12);
    // Any other pose: gripper_pose ∘ ee_pose is the identity.
    Eigen::Isometry3d t =
        Eigen::Translation3d(0.1, -0.2, 0.3) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
    EXPECT_LT((a->gripper_pose(a->ee_pose(t)).matrix() - t.matrix()).norm(), 1e-12);
  }
}

TEST(Workcell, PandaGripperPointsDownAtRest) {
  const Workcell w = load_workcell("panda");
  check_rest_mapping(w);
  // The Panda's rest pose really has the flange looking down (not only by construction of R_g0).
  expect_vec(w.move().ee_rest_rotation.col(2), Eigen::Vector3d(0, 0, -1), 1e-12);
}

TEST(Workcell, Ur5eMatchesSpecNumbers) {
  TANDEM_SKIP_WITHOUT_ASSET("ur5e/ur5e.urdf");
  const Workcell w = load_workcell("ur5e");
  EXPECT_EQ(w.move().robot->dof(), 6);
  EXPECT_EQ(w.move().robot, w.hold().robot);
  expect_vec(w.move().base.translation(), Eigen::Vector3d(0.45, 0.25, 0));
  expect_vec(w.hold().base.translation(), Eigen::Vector3d(-0.45, 0.25, 0));
  EXPECT_DOUBLE_EQ(w.fixture_min_y, 0.15);
  EXPECT_EQ(w.move().gripper.type(), GripperType::Robotiq85);
  EXPECT_FALSE(w.move().gripper.has_ft_sensor());
  // URDF lengths are centimetres there: the shoulder must come out at 8.9159 cm.
  EXPECT_NEAR(w.move().robot->shoulder().z(), 0.089159, 1e-12);
  check_rest_mapping(w);
}

TEST(Workcell, Xarm7MatchesSpecNumbers) {
  TANDEM_SKIP_WITHOUT_ASSET("xarm7/xarm7.urdf");
  const Workcell w = load_workcell("xarm7");
  EXPECT_EQ(w.move().robot->dof(), 7);
  expect_vec(w.move().base.translation(), Eigen::Vector3d(0.3625, 0.25, 0));
  expect_vec(w.hold().base.translation(), Eigen::Vector3d(-0.3625, 0.25, 0));
  EXPECT_DOUBLE_EQ(w.fixture_min_y, 0.15);
  EXPECT_EQ(w.move().gripper.type(), GripperType::Robotiq140);
  EXPECT_TRUE(w.move().gripper.has_ft_sensor());
  EXPECT_FALSE(w.hold().gripper.has_ft_sensor());
  EXPECT_DOUBLE_EQ(w.move().gripper.ft_offset(), 0.03);
  check_rest_mapping(w);
}

TEST(Workcell, UrdfFileGivesBothArmsThatRobot) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/panda.urdf");
  const Workcell w = load_workcell((assets_dir() / "panda/panda.urdf").string());
  EXPECT_EQ(w.name, "panda");
  EXPECT_EQ(w.move().robot, w.hold().robot);
  EXPECT_EQ(w.move().robot->dof(), 7);
  EXPECT_EQ(w.move().robot->links().front().name, "panda_link0");
  EXPECT_EQ(w.move().robot->links().back().name, "panda_link8");
  EXPECT_EQ(w.move().gripper.type(), GripperType::Panda);
  expect_vec(w.move().base.translation(), Eigen::Vector3d(0.45, 0.20, 0));
}

TEST(Workcell, UnknownNameListsKnownNames) {
  const std::string e = error_of("pandaa");
  EXPECT_NE(e.find("unknown workcell 'pandaa'"), std::string::npos) << e;
  EXPECT_NE(e.find("panda, panda_urdf, ur5e, xarm7"), std::string::npos) << e;
  const auto names = known_workcells();
  EXPECT_EQ(names, (std::vector<std::string>{"panda", "panda_urdf", "ur5e", "xarm7"}));
}

TEST(Workcell, MissingAssetsNameTheFileAndTandemAssets) {
  const auto empty = std::filesystem::temp_directory_path() / "tandem_no_assets";
  std::filesystem::create_directories(empty);
  ScopedEnv env("TANDEM_ASSETS", empty.string());
  const std::string e = error_of("ur5e");
  EXPECT_NE(e.find("ur5e/ur5e.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("TANDEM_ASSETS"), std::string::npos) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  EXPECT_EQ(load_workcell("panda").move().robot->dof(), 7);  // the built-in Panda needs no assets
}

TEST(Workcell, MalformedJsonNamesFileAndField) {
  const auto dir = std::filesystem::temp_directory_path() / "tandem_test_workcell";
  std::filesystem::create_directories(dir);
  std::ifstream in(data_dir() / "workcells" / "panda.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string good = ss.str();
  auto write = [&](const std::string& name, const std::string& text) {
    const auto f = dir / name;
    std::ofstream(f) << text;
    return f.string();
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  std::string e =
      error_of(write("bad_base.json", replaced("\"base_xyz\": [0.45, 0.2, 0.0]", "\"base_xyz\": \"left\"")));
  EXPECT_NE(e.find("bad_base.json"), std::string::npos) << e;
  EXPECT_NE(e.find("'arms.move.base_xyz'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected an array of 3 numbers, got string \"left\""), std::string::npos) << e;
  e = error_of(write("bad_gripper.json", replaced("\"type\": \"panda\"", "\"type\": \"hand\"")));
  EXPECT_NE(e.find("'arms.move.gripper.type'"), std::string::npos) << e;
  EXPECT_NE(e.find("got 'hand'"), std::string::npos) << e;
  e = error_of(write("typo.json", replaced("\"ground_safety\"", "\"ground_safty\"")));
  EXPECT_NE(e.find("'ground_safty': unknown field"), std::string::npos) << e;
  e = error_of(write("rest.json", replaced("\"rest\": [0.0,", "\"rest\": [")));
  EXPECT_NE(e.find("'arms.move.robot.rest'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected an array of 7 numbers"), std::string::npos) << e;
  e = error_of(write("truncated.json", good.substr(0, good.size() / 2)));
  EXPECT_NE(e.find("truncated.json"), std::string::npos) << e;
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
  // A number beyond a double's range is bad input like any other (not an internal error).
  e = error_of(write("huge.json", replaced("\"rest\": [0.0,", "\"rest\": [1e999,")));
  EXPECT_NE(e.find("huge.json"), std::string::npos) << e;
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
  e = error_of((dir / "absent.json").string());
  EXPECT_NE(e.find("absent.json"), std::string::npos) << e;
}
