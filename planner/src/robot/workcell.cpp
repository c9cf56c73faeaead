#include "tandem/planner/robot/workcell.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "tandem/planner/error.h"
#include "tandem/planner/json.h"
#include "tandem/planner/paths.h"

namespace tandem::planner {

using nlohmann::json;

const char* to_string(ArmRole role) { return role == ArmRole::Move ? "move" : "hold"; }

Eigen::Isometry3d Arm::gripper_pose(const Eigen::Isometry3d& ee) const {
  Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
  g.linear() = ee.linear() * ee_rest_rotation.transpose() * gripper_rest_rotation;
  g.translation() = ee.translation() - gripper.ft_offset() * (g.linear() * gripper.base_dir());
  return g;
}

Eigen::Isometry3d Arm::ee_pose(const Eigen::Isometry3d& g) const {
  Eigen::Isometry3d ee = Eigen::Isometry3d::Identity();
  ee.linear() = g.linear() * gripper_rest_rotation.transpose() * ee_rest_rotation;
  ee.translation() = g.translation() + gripper.ft_offset() * (g.linear() * gripper.base_dir());
  return ee;
}

Eigen::Isometry3d Arm::gripper_pose_at(const JointRef& q) const { return gripper_pose(robot->tip_pose(q, base)); }

IkSolver Arm::make_ik(const LimitRules& rules, IkOptions options) const {
  return IkSolver(robot, base, joint_bounds(*robot, rules), options);
}

Aabb Workcell::fixture_keepout() const {
  Aabb box;
  box.min = Eigen::Vector3d(-0.5 * fixture_keepout_size.x(), fixture_min_y, table_z);
  box.max = box.min + fixture_keepout_size;
  return box;
}

namespace {

const char* kFormat = "tandem.workcell/1";

// Reads typed fields of one JSON object and reports problems as "FILE: field 'a.b.c': expected X, got Y".
class Reader {
 public:
  Reader(const json& j, std::string file, std::string path) : j_(j), file_(std::move(file)), path_(std::move(path)) {
    if (!j_.is_object()) fail("", "an object", j_);
  }

  [[noreturn]] void fail(const std::string& key, const std::string& expected, const json& got) const {
    throw InputError(file_ + ": field '" + field(key) + "': expected " + expected + ", got " + describe(got));
  }
  [[noreturn]] void missing(const std::string& key, const std::string& expected) const {
    throw InputError(file_ + ": field '" + field(key) + "': expected " + expected + ", got nothing (missing)");
  }
  std::string field(const std::string& key) const {
    return path_.empty() ? key : key.empty() ? path_ : path_ + "." + key;
  }
  const std::string& file() const { return file_; }
  bool has(const std::string& key) const { return j_.contains(key); }

  // Unknown keys are typos more often than extensions: reject them.
  void only(std::initializer_list<const char*> keys) const {
    const std::set<std::string> allowed(keys.begin(), keys.end());
    for (const auto& [k, v] : j_.items())
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        throw InputError(file_ + ": field '" + field(k) + "': unknown field (known here: " + list + ")");
      }
  }
  Reader object(const std::string& key) const {
    if (!has(key)) missing(key, "an object");
    return Reader(j_.at(key), file_, field(key));
  }
  double number(const std::string& key) const {
    if (!has(key)) missing(key, "a number");
    const json& v = j_.at(key);
    if (!v.is_number()) fail(key, "a number", v);
    return v.get<double>();
  }
  double number_or(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }
  bool boolean_or(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    if (!j_.at(key).is_boolean()) fail(key, "true or false", j_.at(key));
    return j_.at(key).get<bool>();
  }
  std::string string(const std::string& key) const {
    if (!has(key)) missing(key, "a string");
    if (!j_.at(key).is_string()) fail(key, "a string", j_.at(key));
    return j_.at(key).get<std::string>();
  }
  Eigen::VectorXd vector(const std::string& key, int size = -1) const {
    const std::string expected = size < 0 ? "an array of numbers" : "an array of " + std::to_string(size) + " numbers";
    if (!has(key)) missing(key, expected);
    const json& v = j_.at(key);
    if (!v.is_array() || (size >= 0 && static_cast<int>(v.size()) != size)) fail(key, expected, v);
    Eigen::VectorXd out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) fail(key, expected, v);
      out[static_cast<Eigen::Index>(i)] = v[i].get<double>();
    }
    return out;
  }
  Eigen::Vector3d vec3(const std::string& key) const { return vector(key, 3); }
  Eigen::Vector3d vec3_or(const std::string& key, const Eigen::Vector3d& fallback) const {
    return has(key) ? vec3(key) : fallback;
  }
  double positive(const std::string& key, double fallback) const {
    const double v = number_or(key, fallback);
    if (!(v > 0)) fail(key, "a positive number", j_.at(key));
    return v;
  }

 private:
  static std::string describe(const json& v) {
    std::string s = v.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return std::string(v.type_name()) + " " + s;
  }
  const json& j_;
  std::string file_, path_;
};

// Root link, and the deepest link below it through revolute/continuous/fixed joints (most revolute joints, then
// most joints, first in child order on ties): the chain a user's URDF means.
std::pair<std::string, std::string> longest_chain(const std::filesystem::path& urdf) {
  std::ifstream in(urdf);
  if (!in) throw InputError("robot URDF " + urdf.string() + ": file not found or unreadable");
  std::stringstream ss;
  ss << in.rdbuf();
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(ss.str());
  if (!model || !model->getRoot()) throw InputError("robot URDF " + urdf.string() + ": not a valid URDF document");
  std::pair<int, int> best{-1, -1};
  std::string tip;
  std::function<void(const urdf::LinkConstSharedPtr&, int, int)> walk = [&](const urdf::LinkConstSharedPtr& l,
                                                                            int revolute, int all) {
    if (std::make_pair(revolute, all) > best) {
      best = {revolute, all};
      tip = l->name;
    }
    for (const auto& j : l->child_joints) {
      const bool turns = j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS;
      if (!turns && j->type != urdf::Joint::FIXED) continue;
      if (const auto child = model->getLink(j->child_link_name)) walk(child, revolute + (turns ? 1 : 0), all + 1);
    }
  };
  walk(model->getRoot(), 0, 0);
  if (best.first < 1) throw InputError("robot URDF " + urdf.string() + ": no revolute joint below the root link");
  return {model->getRoot()->name, tip};
}

struct RobotCache {
  std::map<std::string, std::shared_ptr<const RobotModel>> models;
};

std::filesystem::path resolve_asset(const std::string& source) {
  const std::filesystem::path p(source);
  return p.is_absolute() ? p : assets_dir() / p;
}

std::shared_ptr<const RobotModel> load_robot(const Reader& r, RobotCache& cache) {
  const std::string source = r.string("source");
  if (source == "builtin:panda") {
    r.only({"source", "rest"});
    auto& m = cache.models[source];
    if (!m) m = RobotModel::builtin_panda();
    return m;
  }
  if (source.rfind("builtin:", 0) == 0)
    r.fail("source", "\"builtin:panda\" or a URDF path relative to the assets folder", json(source));
  r.only({"source", "base_link", "tip_link", "urdf_scale", "mesh_scale", "rest"});
  UrdfChainSpec spec;
  spec.urdf = resolve_asset(source);
  spec.base_link = r.string("base_link");
  spec.tip_link = r.string("tip_link");
  spec.urdf_scale = r.positive("urdf_scale", 1.0);
  spec.mesh_scale = r.positive("mesh_scale", 1.0);
  if (!std::filesystem::exists(spec.urdf))
    throw InputError(r.file() + ": robot URDF " + spec.urdf.string() + " (field '" + r.field("source") +
                     "') not found; it comes with the shared assets: set TANDEM_ASSETS to the folder that holds '" +
                     source + "'");
  const std::string key = spec.urdf.string() + "|" + spec.base_link + "|" + spec.tip_link + "|" +
                          std::to_string(spec.urdf_scale) + "|" + std::to_string(spec.mesh_scale);
  auto& m = cache.models[key];
  if (!m) m = RobotModel::from_urdf(spec);
  return m;
}

Eigen::VectorXd rest_of(const Reader& r, const RobotModel& model) {
  if (!r.has("rest")) {
    // No rest given (a user's URDF): zero, clipped into the limits.
    return Eigen::VectorXd::Zero(model.dof()).cwiseMax(model.lower_limits()).cwiseMin(model.upper_limits());
  }
  const Eigen::VectorXd rest = r.vector("rest", model.dof());
  for (int k = 0; k < model.dof(); ++k)
    if (rest[k] < model.joints()[k].lower || rest[k] > model.joints()[k].upper)
      throw InputError(r.file() + ": field '" + r.field("rest") + "': joint '" + model.joints()[k].name +
                       "' = " + std::to_string(rest[k]) + " is outside its limits [" +
                       std::to_string(model.joints()[k].lower) + ", " + std::to_string(model.joints()[k].upper) + "]");
  return rest;
}

// R_g0: the rotation taking the gripper's (base-dir, l2r) onto world ((0,0,1), R_base·(0,−1,0)) (SPEC 1.4).
Eigen::Matrix3d gripper_rest_rotation(const Gripper& g, const Eigen::Matrix3d& base_rotation,
                                      const std::string& where) {
  auto frame = [&](const Eigen::Vector3d& a, Eigen::Vector3d b) {
    b -= b.dot(a) * a;  // a tilted base would leave b not quite perpendicular to a
    if (b.norm() < 1e-9) throw InputError(where + ": the arm base rotation leaves no horizontal l2r direction");
    b.normalize();
    Eigen::Matrix3d f;
    f << a, b, a.cross(b);
    return f;
  };
  const Eigen::Matrix3d world = frame(Eigen::Vector3d::UnitZ(), base_rotation * Eigen::Vector3d(0, -1, 0));
  return world * frame(g.base_dir(), g.l2r()).transpose();
}

Arm load_arm(ArmRole role, const json& defaults_robot, const json& defaults_gripper, const Reader& a,
             const json& arm_json, double reduced_grasps, double reduced_motion, RobotCache& cache) {
  a.only({"base_xyz", "base_rpy", "joint1_clamp", "workspace", "robot", "gripper"});
  Arm arm;
  arm.role = role;
  const Eigen::Vector3d xyz = a.vec3("base_xyz"), rpy = a.vec3("base_rpy");
  arm.base = Eigen::Isometry3d::Identity();
  arm.base.linear() = rpy_rotation(rpy.x(), rpy.y(), rpy.z());
  arm.base.translation() = xyz;

  // An arm may override fields of the workcell-wide robot and gripper (e.g. the F/T sensor of one arm).
  json robot_json = defaults_robot, gripper_json = defaults_gripper;
  if (arm_json.contains("robot")) robot_json.merge_patch(arm_json.at("robot"));
  if (arm_json.contains("gripper")) gripper_json.merge_patch(arm_json.at("gripper"));
  const std::string prefix = a.field("");
  const Reader robot(robot_json, a.file(), prefix + ".robot");
  arm.robot = load_robot(robot, cache);
  arm.rest = rest_of(robot, *arm.robot);

  const Reader gr(gripper_json, a.file(), prefix + ".gripper");
  gr.only({"type", "ft_sensor", "mesh_dir"});
  const GripperType type = parse_gripper_type(gr.string("type"), a.file() + ": field '" + gr.field("type") + "'");
  std::filesystem::path mesh_dir;
  if (gr.has("mesh_dir")) {
    mesh_dir = resolve_asset(gr.string("mesh_dir"));
    if (!std::filesystem::exists(mesh_dir))
      throw InputError(a.file() + ": field '" + gr.field("mesh_dir") + "': folder " + mesh_dir.string() +
                       " not found; set TANDEM_ASSETS to the shared assets folder");
  }
  arm.gripper = Gripper::make(type, gr.boolean_or("ft_sensor", false), mesh_dir);

  LimitRules clamp;
  if (a.has("joint1_clamp")) {
    const Reader c = a.object("joint1_clamp");
    c.only({"max", "min"});
    if (c.has("max")) clamp.joint1_max = c.number("max");
    if (c.has("min")) clamp.joint1_min = c.number("min");
  }
  arm.grasp_limits = arm.motion_limits = clamp;
  arm.grasp_limits.reduced_limit = reduced_grasps;
  arm.motion_limits.reduced_limit = reduced_motion;
  joint_bounds(*arm.robot, arm.grasp_limits);  // throws now, naming the joint, when the rules leave nothing
  joint_bounds(*arm.robot, arm.motion_limits);

  const Reader ws = a.object("workspace");
  ws.only({"below", "above"});
  arm.workspace.min = xyz - ws.vec3("below");
  arm.workspace.max = xyz + ws.vec3("above");

  arm.ee_rest_rotation = arm.robot->tip_pose(arm.rest, arm.base).linear();
  arm.gripper_rest_rotation = gripper_rest_rotation(arm.gripper, arm.base.linear(), a.file() + ": " + prefix);
  return arm;
}

Workcell parse_workcell(const json& j, const std::filesystem::path& file) {
  const Reader r(j, file.string(), "");
  r.only({"format", "name", "description", "table_z", "assembly_centre", "fixture", "buffers", "ground_safety",
          "reduced_limit", "robot", "gripper", "arms"});
  if (r.string("format") != kFormat) r.fail("format", std::string("\"") + kFormat + "\"", j.at("format"));
  Workcell w;
  w.source = file;
  w.name = r.has("name") ? r.string("name") : file.stem().string();
  w.table_z = r.number_or("table_z", 0.0);
  w.assembly_centre = r.vec3_or("assembly_centre", w.assembly_centre);
  if (r.has("fixture")) {
    const Reader f = r.object("fixture");
    f.only({"min_y", "keepout_size"});
    w.fixture_min_y = f.number_or("min_y", w.fixture_min_y);
    w.fixture_keepout_size = f.vec3_or("keepout_size", w.fixture_keepout_size);
  }
  if (r.has("buffers")) {
    const Reader b = r.object("buffers");
    b.only({"finger", "hand", "arm", "part", "ground"});
    w.buffers.finger = b.number_or("finger", w.buffers.finger);
    w.buffers.hand = b.number_or("hand", w.buffers.hand);
    w.buffers.arm = b.number_or("arm", w.buffers.arm);
    w.buffers.part = b.number_or("part", w.buffers.part);
    w.buffers.ground = b.number_or("ground", w.buffers.ground);
  }
  w.ground_safety = r.number_or("ground_safety", w.ground_safety);
  double reduced_grasps = 0.1, reduced_motion = 0.0;  // SPEC 1.4: grasp generation 0.1, motion planning 0
  if (r.has("reduced_limit")) {
    const Reader rl = r.object("reduced_limit");
    rl.only({"grasps", "motion"});
    reduced_grasps = rl.number_or("grasps", reduced_grasps);
    reduced_motion = rl.number_or("motion", reduced_motion);
  }
  r.object("robot");
  r.object("gripper");
  const Reader arms = r.object("arms");
  arms.only({"move", "hold"});
  RobotCache cache;
  for (ArmRole role : {ArmRole::Move, ArmRole::Hold}) {
    const std::string key = to_string(role);
    w.arms[static_cast<int>(role)] = load_arm(role, j.at("robot"), j.at("gripper"), arms.object(key),
                                              j.at("arms").at(key), reduced_grasps, reduced_motion, cache);
  }
  return w;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::vector<std::string> known_workcells() {
  std::vector<std::string> names;
  const auto dir = data_dir() / "workcells";
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".json") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

Workcell load_workcell(const std::string& name_or_file) {
  if (ends_with(name_or_file, ".urdf")) {
    // A user's own robot on both arms: the Panda workcell's numbers, the Panda hand, its URDF's longest chain.
    const std::filesystem::path urdf = std::filesystem::absolute(name_or_file);
    if (!std::filesystem::exists(urdf)) throw InputError("workcell URDF " + urdf.string() + ": file not found");
    const auto template_file = data_dir() / "workcells" / "panda.json";
    json j = codec::read_json_file(template_file, "workcell file");
    const auto [base, tip] = longest_chain(urdf);
    j["name"] = urdf.stem().string();
    j["robot"] = {
        {"source", urdf.string()}, {"base_link", base}, {"tip_link", tip}, {"urdf_scale", 1.0}, {"mesh_scale", 1.0}};
    j["gripper"] = {{"type", "panda"}};
    for (const char* arm : {"move", "hold"}) {
      j["arms"][arm].erase("robot");
      j["arms"][arm].erase("gripper");
    }
    return parse_workcell(j, urdf);
  }
  std::filesystem::path file;
  if (name_or_file.find('/') != std::string::npos || ends_with(name_or_file, ".json")) {
    file = name_or_file;
  } else {
    file = data_dir() / "workcells" / (name_or_file + ".json");
    if (!std::filesystem::exists(file)) {
      std::string list;
      for (const auto& n : known_workcells()) list += (list.empty() ? "" : ", ") + n;
      throw InputError("unknown workcell '" + name_or_file + "'; known workcells: " + list +
                       " (or give a workcell .json file or a robot .urdf file)");
    }
  }
  return parse_workcell(codec::read_json_file(file, "workcell file"), file);
}

}  // namespace tandem::planner
