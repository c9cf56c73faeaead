// Forward kinematics of the URDF and built-in models against DH tables evaluated independently here, plus the
// enclosure of the built-in Panda collision shapes and the error messages of the URDF loader.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "tandem/planner/error.h"
#include "tandem/planner/paths.h"
#include "tandem/planner/robot/robot.h"
#include "test_helpers.h"

using namespace tandem::planner;

namespace {

const double kPi = std::acos(-1.0);

// Craig (modified) DH link transform: RotX(alpha)·TransX(a)·RotZ(theta)·TransZ(d), written out as a matrix.
Eigen::Matrix4d mdh(double a, double alpha, double d, double theta) {
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Matrix4d t;
  t << ct, -st, 0, a,                  //
      st * ca, ct * ca, -sa, -d * sa,  //
      st * sa, ct * sa, ca, d * ca,    //
      0, 0, 0, 1;
  return t;
}

// Classic (standard) DH link transform: RotZ(theta)·TransZ(d)·TransX(a)·RotX(alpha).
Eigen::Matrix4d sdh(double a, double alpha, double d, double theta) {
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Matrix4d t;
  t << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,   //
      0, sa, ca, d,                    //
      0, 0, 0, 1;
  return t;
}

// Franka's published table (modified DH), metres; the flange is 0.107 m along the last z axis.
// Returns the frames of links 1..7 and the flange (8 matrices).
std::vector<Eigen::Matrix4d> panda_dh(const Eigen::VectorXd& q) {
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double al[7] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2};
  std::vector<Eigen::Matrix4d> out;
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 7; ++i) out.push_back(t = t * mdh(a[i], al[i], d[i], q[i]));
  out.push_back(t * mdh(0, 0, 0.107, 0));
  return out;
}

Eigen::Isometry3d to_iso(const Eigen::Matrix4d& m) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = m.topLeftCorner<3, 3>();
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

void expect_pose_near(const Eigen::Isometry3d& got, const Eigen::Isometry3d& want, double tol,
                      const std::string& what) {
  EXPECT_LT((got.translation() - want.translation()).norm(), tol)
      << what << "\n got " << got.translation().transpose() << "\nwant " << want.translation().transpose();
  EXPECT_LT((got.linear() - want.linear()).norm(), tol) << what << "\n got\n"
                                                        << got.linear() << "\nwant\n"
                                                        << want.linear();
}

std::vector<Eigen::VectorXd> test_configurations(const RobotModel& m, int random_count) {
  std::vector<Eigen::VectorXd> qs;
  qs.push_back(Eigen::VectorXd::Zero(m.dof()));
  if (m.dof() == 7) {
    Eigen::VectorXd rest(7);
    rest << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
    qs.push_back(rest);
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < random_count; ++i) {
    Eigen::VectorXd q(m.dof());
    for (int k = 0; k < m.dof(); ++k) q[k] = m.joints()[k].lower + u(rng) * (m.joints()[k].upper - m.joints()[k].lower);
    qs.push_back(q);
  }
  return qs;
}

std::filesystem::path asset(const std::string& rel) { return assets_dir() / rel; }


UrdfChainSpec panda_spec(bool geometry) {
  return {asset("panda/panda.urdf"), "panda_link0", "panda_link8", 1.0, 0.01, geometry};
}

// Every link frame and the flange of a Panda model against the DH table, at zero, rest and random configurations.
void check_panda_against_dh(const RobotModel& m) {
  ASSERT_EQ(m.dof(), 7);
  ASSERT_EQ(m.links().size(), 9u);
  const Eigen::Isometry3d base =
      Eigen::Translation3d(0.45, 0.2, 0) * Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ());
  for (const auto& q : test_configurations(m, 20)) {
    const auto dh = panda_dh(q);
    const ChainPoses p = m.forward(q, base);
    for (int i = 1; i <= 8; ++i)
      expect_pose_near(p.links[i], base * to_iso(dh[i - 1]), 1e-9,
                       m.links()[i].name + " at q=" + ::testing::PrintToString(q.transpose()));
    expect_pose_near(p.tip, base * to_iso(dh[7]), 1e-9, "tip");
    expect_pose_near(m.tip_pose(q, base), p.tip, 1e-12, "tip_pose vs forward");
  }
}

}  // namespace

TEST(Kinematics, PandaUrdfMatchesPublishedDh) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/panda.urdf");
  const auto m = RobotModel::from_urdf(panda_spec(false));
  check_panda_against_dh(*m);
}

TEST(Kinematics, PandaUrdfLimitsUseSoftLimits) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/panda.urdf");
  const auto m = RobotModel::from_urdf(panda_spec(false));
  const double lo[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double hi[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  for (int k = 0; k < 7; ++k) {
    EXPECT_DOUBLE_EQ(m->joints()[k].lower, lo[k]) << k;
    EXPECT_DOUBLE_EQ(m->joints()[k].upper, hi[k]) << k;
  }
  EXPECT_DOUBLE_EQ(m->joints()[0].hard_upper, 2.9671);
  EXPECT_DOUBLE_EQ(m->joints()[0].velocity, 2.175);
  EXPECT_DOUBLE_EQ(m->joints()[6].effort, 12);
  EXPECT_NEAR(m->tip_offset().translation().z(), 0.107, 1e-15);
}

TEST(Kinematics, BuiltinPandaMatchesPublishedDh) {
  const auto m = RobotModel::builtin_panda();
  EXPECT_EQ(m->source(), "builtin:panda");
  check_panda_against_dh(*m);
  EXPECT_DOUBLE_EQ(m->joints()[3].upper, -0.0698);
  EXPECT_DOUBLE_EQ(m->joints()[5].lower, -0.0175);
}

// The shared ur5e.urdf carries UR5 dimensions with a modified wrist (d1 = 8.9159 cm, shoulder offset 13.585,
// elbow offset −11.97, wrist-2 offset 12.7, wrist-3 10, tool 8.23 cm), not the published UR5e table (d1 = 0.1625 m,
// d4 = 0.1333, d5 = 0.0997, d6 = 0.0996). tandem plans with the URDF the reference uses, so the comparison is
// against the standard-DH equivalent of these URDF numbers: d1 = 0.089159, a2 = −0.425, a3 = −0.39225,
// d4 = 0.13585 − 0.1197 + 0.127 = 0.14315, d5 = 0.10, d6 = 0.0823, alpha = (π/2, 0, 0, π/2, −π/2, 0).
// The URDF base_link is the DH base turned by π about z (at q = 0 the URDF puts the wrist at +x, DH at −x), and its
// ee_link is the DH tool frame times Rx(π/2)·Rz(π/2) (the URDF's wrist rotations chain Ry(π/2)·Ry(π/2)·Rz(π/2)).
TEST(Kinematics, Ur5eUrdfMatchesDhOfItsDimensions) {
  TANDEM_SKIP_WITHOUT_ASSET("ur5e/ur5e.urdf");
  const auto m = RobotModel::from_urdf({asset("ur5e/ur5e.urdf"), "base_link", "ee_link", 0.01, 0.01, false});
  ASSERT_EQ(m->dof(), 6);
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double d[6] = {0.089159, 0, 0, 0.14315, 0.10, 0.0823};
  const double al[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  Eigen::Matrix4d pre = Eigen::Matrix4d::Identity(), post = Eigen::Matrix4d::Identity();
  pre.topLeftCorner<3, 3>() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  post.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Eigen::Isometry3d base =
      Eigen::Translation3d(-0.45, 0.25, 0) * Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ());
  auto configs = test_configurations(*m, 20);
  Eigen::VectorXd rest(6);
  rest << 0, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0;
  configs.push_back(rest);
  for (const auto& q : configs) {
    Eigen::Matrix4d t = pre;
    for (int i = 0; i < 6; ++i) t = t * sdh(a[i], al[i], d[i], q[i]);
    expect_pose_near(m->tip_pose(q, base), base * to_iso(t * post), 1e-9,
                     "ur5e tip at " + ::testing::PrintToString(q.transpose()));
  }
  EXPECT_DOUBLE_EQ(m->joints()[2].lower, -3.14159265359);  // no safety_controller: the <limit> value
}

TEST(Kinematics, Xarm7UrdfLoads) {
  TANDEM_SKIP_WITHOUT_ASSET("xarm7/xarm7.urdf");
  const auto m = RobotModel::from_urdf({asset("xarm7/xarm7.urdf"), "linkbase", "link7", 1.0, 0.01, true});
  EXPECT_EQ(m->dof(), 7);
  EXPECT_NEAR(m->shoulder().z(), 0.267, 1e-12);
  for (const auto& l : m->links()) EXPECT_EQ(l.convex.size(), 1u) << l.name;
  // Link geometry is in metres: the base housing is a few centimetres to decimetres across.
  const Aabb box = compute_stats(m->links()[0].convex[0]).aabb;
  EXPECT_GT(box.extent().maxCoeff(), 0.05);
  EXPECT_LT(box.extent().maxCoeff(), 0.5);
}

// Each built-in Panda link shape, in its link frame, must contain the convex hull of the real collision mesh
// (hull vertices inside every face plane, within 1 mm). Link frames coincide (checked above against the DH table),
// so the zero pose per link frame covers every configuration.
TEST(Kinematics, BuiltinPandaShapesEncloseRealLinks) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/panda.urdf");
  const auto real = RobotModel::from_urdf(panda_spec(true));
  const auto builtin = RobotModel::builtin_panda();
  for (int i = 0; i <= 7; ++i) {
    const auto& r = real->links()[i];
    const auto& b = builtin->links()[i];
    ASSERT_EQ(r.name, b.name);
    ASSERT_EQ(r.convex.size(), 1u) << r.name;
    ASSERT_EQ(b.convex.size(), 1u) << b.name;
    const TriMesh& hull = b.convex[0];
    EXPECT_GT(compute_stats(hull).volume, 0) << b.name;
    double worst = -1;
    for (const auto& v : r.convex[0].vertices) {
      double outside = -1;  // largest signed distance to a face plane: > 0 means outside the convex shape
      for (const auto& f : hull.faces) {
        const Eigen::Vector3d& p0 = hull.vertices[f[0]];
        const Eigen::Vector3d n = (hull.vertices[f[1]] - p0).cross(hull.vertices[f[2]] - p0).normalized();
        outside = std::max(outside, n.dot(v - p0));
      }
      worst = std::max(worst, outside);
    }
    EXPECT_LE(worst, 1e-3) << b.name << ": a real hull vertex lies " << worst * 1000
                           << " mm outside the built-in shape";
    // Conservative but not absurd: at most 2.5x the real volume.
    EXPECT_LT(compute_stats(hull).volume, 2.5 * compute_stats(r.convex[0]).volume) << b.name;
    std::cout << b.name << ": worst " << worst * 1000 << " mm, volume ratio "
              << compute_stats(hull).volume / compute_stats(r.convex[0]).volume << "\n";
  }
}

TEST(Kinematics, UrdfErrorsNameFileAndLink) {
  const auto dir = std::filesystem::temp_directory_path() / "tandem_test_kinematics";
  std::filesystem::create_directories(dir);
  const auto file = dir / "two_links.urdf";
  std::ofstream(file) << R"(<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  auto message = [&](const UrdfChainSpec& s) {
    try {
      RobotModel::from_urdf(s);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({dir / "missing.urdf", "a", "b"}).find("missing.urdf"), std::string::npos);
  const std::string unknown = message({file, "a", "zz"});
  EXPECT_NE(unknown.find("'zz' not found"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("two_links.urdf"), std::string::npos) << unknown;
  const std::string reversed = message({file, "b", "a"});
  EXPECT_NE(reversed.find("not below base link 'b'"), std::string::npos) << reversed;
  const std::string prismatic = message({file, "a", "c"});
  EXPECT_NE(prismatic.find("joint 'j2'"), std::string::npos) << prismatic;
  EXPECT_NE(prismatic.find("got prismatic"), std::string::npos) << prismatic;
  const auto ok = RobotModel::from_urdf({file, "a", "b"});
  EXPECT_EQ(ok->dof(), 1);
  EXPECT_EQ(ok->links().size(), 2u);
}

// URDF <inertial>: the inertial frame's rotation turns the tensor, its origin is a length (scaled by urdf_scale), and
// a fixed child link is folded into the moving body with the parallel-axis theorem (checked against point-mass sums
// written out here).
TEST(Kinematics, UrdfInertialsFoldFixedLinksIntoTheirJointBody) {
  const std::string xml = R"(<robot name="r">
    <link name="base"><inertial><mass value="9"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
      </inertial></link>
    <link name="arm"><inertial><origin xyz="0 0 50" rpy="0 0 1.5707963267948966"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.02"/></inertial></link>
    <link name="tool"><inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
    <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
    <joint name="fix" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="100 0 0"/></joint>
  </robot>)";
  const auto m = RobotModel::from_urdf_string(xml, {"inline.urdf", "base", "tool", 0.01, 1.0, false});
  ASSERT_EQ(m->links().size(), 3u);
  // The arm's own inertial: centre 0.5 m up (50 cm), tensor turned 90° about z (x and y moments swap).
  const Inertial& arm = m->links()[1].inertial;
  EXPECT_DOUBLE_EQ(arm.mass, 2.0);
  EXPECT_NEAR((arm.com - Eigen::Vector3d(0, 0, 0.5)).norm(), 0, 1e-12);
  EXPECT_NEAR(arm.inertia(0, 0), 0.03, 1e-12);
  EXPECT_NEAR(arm.inertia(1, 1), 0.01, 1e-12);
  EXPECT_NEAR(arm.inertia(2, 2), 0.02, 1e-12);
  // Joint body = arm + tool at (1, 0, 0): mass 3, centre (1/3, 0, 1/3); about that centre each part adds its own
  // tensor plus m·(|d|²·1 − d·dᵀ), d = its centre − the body centre, written out per entry below.
  const Inertial& body = m->body_inertial(0);
  EXPECT_DOUBLE_EQ(body.mass, 3.0);
  const Eigen::Vector3d c(1.0 / 3, 0, 1.0 / 3);
  EXPECT_NEAR((body.com - c).norm(), 0, 1e-12);
  const Eigen::Vector3d da = Eigen::Vector3d(0, 0, 0.5) - c, dt = Eigen::Vector3d(1, 0, 0) - c;
  const double ixx = 0.03 + 0.004 + 2 * (da.y() * da.y() + da.z() * da.z()) + 1 * (dt.y() * dt.y() + dt.z() * dt.z());
  const double izz = 0.02 + 0.004 + 2 * (da.x() * da.x() + da.y() * da.y()) + 1 * (dt.x() * dt.x() + dt.y() * dt.y());
  const double ixz = -2 * da.x() * da.z() - 1 * dt.x() * dt.z();
  EXPECT_NEAR(body.inertia(0, 0), ixx, 1e-12);
  EXPECT_NEAR(body.inertia(2, 2), izz, 1e-12);
  EXPECT_NEAR(body.inertia(0, 2), ixz, 1e-12);
  EXPECT_NEAR(body.inertia(2, 0), ixz, 1e-12);
  EXPECT_EQ(body.problem(), "");
}

TEST(Kinematics, UnphysicalInertialIsRefusedNamingTheLink) {
  // Principal moments 1, 1, 3: 1 + 1 < 3, which no rigid body has.
  const std::string xml = R"(<robot name="r"><link name="a"/>
    <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"/></inertial>
    </link>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  try {
    RobotModel::from_urdf_string(xml, {"bad_inertia.urdf", "a", "b", 1.0, 1.0, false});
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("link 'b'"), std::string::npos) << m;
    EXPECT_NE(m.find("triangle inequality"), std::string::npos) << m;
  }
}

// The built-in Panda carries Gaz et al.'s identified link dynamics: ~16 kg of moving links (the datasheet's 18 kg
// includes the base), every tensor physical, and the flange frame adds nothing to link 7.
TEST(Kinematics, BuiltinPandaHasIdentifiedDynamics) {
  const auto m = RobotModel::builtin_panda();
  double total = 0;
  for (int k = 0; k < m->dof(); ++k) {
    const Inertial& b = m->body_inertial(k);
    EXPECT_GT(b.mass, 0.5) << k;
    EXPECT_EQ(b.problem(), "") << k;
    total += b.mass;
  }
  EXPECT_NEAR(total, 16.062, 0.01);
  EXPECT_NEAR(m->body_inertial(3).mass, 3.587895, 1e-9);
  EXPECT_NEAR(m->body_inertial(6).com.z(), 6.1597e-02, 1e-12);
}

// The shared panda.urdf has placeholder inertials (0.1 kg·m² on every axis of every link, round masses): they load,
// and they are not the identified ones — which is why the Panda workcells verify with builtin:panda.
TEST(Kinematics, SharedPandaUrdfInertialsArePlaceholders) {
  TANDEM_SKIP_WITHOUT_ASSET("panda/panda.urdf");
  const auto m = RobotModel::from_urdf(panda_spec(false));
  EXPECT_NEAR(m->body_inertial(0).mass, 2.7, 1e-12);
  EXPECT_NEAR(m->links()[1].inertial.inertia(0, 0), 0.1, 1e-12);
  // link8 (mass 0, tensor 0.1) is folded into link 7's body: tensors add, the centre stays.
  EXPECT_NEAR(m->body_inertial(6).mass, 0.2, 1e-12);
  EXPECT_NEAR(m->body_inertial(6).inertia(2, 2), 0.2, 1e-12);
}
