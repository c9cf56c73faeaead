// The tandem.motion/1 document and its exact round trip. Every number of the result is written as it is (doubles
// in their shortest exact form), so reading a document back and writing it again gives the same document.

#include "tandem/planner/error.h"
#include "tandem/planner/format.h"
#include "tandem/planner/motion.h"

namespace tandem::planner {
namespace {

using nlohmann::json;

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

json rows(const std::vector<Eigen::VectorXd>& m) {
  json out = json::array();
  for (const auto& v : m) out.push_back(vec(v));
  return out;
}

json pose_json(const Pose& p) {
  const Eigen::Quaterniond& q = p.rotation;
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

json arm_state_json(const ArmState& s) {
  json held = nullptr;
  if (s.held) held = {{"part", s.held->part}, {"pose_in_gripper", pose_json(s.held->in_gripper)}};
  return {{"joints", vec(s.q)}, {"opening", s.opening}, {"held", held}};
}

json optional_text(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }

json task_json(const MotionTask& t, std::size_t index) {
  json parts = json::array(), contacts = json::array();
  for (const PartPlacement& p : t.parts)
    parts.push_back({{"id", p.part},
                     {"place", to_string(p.place)},
                     {"arm", p.arm ? json(to_string(*p.arm)) : json(nullptr)},
                     {"pose", pose_json(p.pose)}});
  for (const ContactWindow& c : t.contacts) contacts.push_back({{"from", c.from_s}, {"to", c.to_s}, {"with", c.with}});
  return {{"index", index},
          {"arm", to_string(t.arm)},
          {"kind", to_string(t.kind)},
          {"part", optional_text(t.part)},
          {"step", t.step},
          {"start_time", t.start_s},
          {"duration", t.duration_s},
          {"trapezoid_duration", t.trapezoid_duration_s},
          {"joint_names", t.joint_names},
          {"times", t.trajectory.times},
          {"positions", rows(t.trajectory.positions)},
          {"velocities", rows(t.trajectory.velocities)},
          {"accelerations", rows(t.trajectory.accelerations)},
          {"gripper",
           {{"opening_from", t.opening_from},
            {"opening_to", t.opening_to},
            {"width_from_m", t.width_from_m},
            {"width_to_m", t.width_to_m}}},
          {"start_state", {{"move", arm_state_json(t.start[0])}, {"hold", arm_state_json(t.start[1])}}},
          {"parts", parts},
          {"contacts", contacts},
          {"seed", t.seed},
          {"buffered", t.buffered}};
}

// --- reading ---------------------------------------------------------------------------------------------------

[[noreturn]] void bad(const std::string& what) { throw InputError("motion checkpoint: " + what); }

Eigen::VectorXd vec_from(const json& j) {
  const auto v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::vector<Eigen::VectorXd> rows_from(const json& j) {
  std::vector<Eigen::VectorXd> out;
  for (const auto& r : j) out.push_back(vec_from(r));
  return out;
}

Pose pose_from(const json& j) {
  const auto p = j.at("position").get<std::vector<double>>();
  const auto q = j.at("quaternion_wxyz").get<std::vector<double>>();
  if (p.size() != 3 || q.size() != 4) bad("a pose needs 3 position and 4 quaternion numbers, got " + j.dump());
  Pose out;
  out.position = Eigen::Vector3d(p[0], p[1], p[2]);
  out.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  return out;
}

ArmRole arm_from(const json& j) {
  const std::string s = j.get<std::string>();
  if (s == "move") return ArmRole::Move;
  if (s == "hold") return ArmRole::Hold;
  bad("arm must be \"move\" or \"hold\", got \"" + s + "\"");
}

TaskKind kind_from(const std::string& s) {
  for (int k = 0; k <= static_cast<int>(TaskKind::Gripper); ++k)
    if (s == to_string(static_cast<TaskKind>(k))) return static_cast<TaskKind>(k);
  bad("unknown task kind \"" + s + "\"");
}

PartPlace place_from(const std::string& s) {
  for (PartPlace p : {PartPlace::Fixture, PartPlace::Assembled, PartPlace::Held})
    if (s == to_string(p)) return p;
  bad("unknown part place \"" + s + "\"");
}

std::string part_from(const json& j, const Assembly& assembly) {
  if (j.is_null()) return "";
  const std::string id = j.get<std::string>();
  if (!assembly.find(id)) bad("part '" + id + "' is not in the assembly");
  return id;
}

ArmState arm_state_from(const json& j, const Assembly& assembly) {
  ArmState s;
  s.q = vec_from(j.at("joints"));
  s.opening = j.at("opening").get<double>();
  const json& held = j.at("held");
  if (!held.is_null()) s.held = HeldPart{part_from(held.at("part"), assembly), pose_from(held.at("pose_in_gripper"))};
  return s;
}

MotionTask task_from(const json& j, const Assembly& assembly) {
  MotionTask t;
  t.arm = arm_from(j.at("arm"));
  t.kind = kind_from(j.at("kind").get<std::string>());
  t.part = part_from(j.at("part"), assembly);
  t.step = j.at("step").get<int>();
  t.start_s = j.at("start_time").get<double>();
  t.duration_s = j.at("duration").get<double>();
  t.trapezoid_duration_s = j.at("trapezoid_duration").get<double>();
  t.joint_names = j.at("joint_names").get<std::vector<std::string>>();
  t.trajectory.times = j.at("times").get<std::vector<double>>();
  t.trajectory.positions = rows_from(j.at("positions"));
  t.trajectory.velocities = rows_from(j.at("velocities"));
  t.trajectory.accelerations = rows_from(j.at("accelerations"));
  const std::size_t n = t.trajectory.times.size();
  if (t.trajectory.positions.size() != n || t.trajectory.velocities.size() != n ||
      t.trajectory.accelerations.size() != n)
    bad("task " + j.at("index").dump() + ": " + std::to_string(n) + " times but " +
        std::to_string(t.trajectory.positions.size()) + " positions, " +
        std::to_string(t.trajectory.velocities.size()) + " velocities, " +
        std::to_string(t.trajectory.accelerations.size()) + " accelerations");
  for (const auto& q : t.trajectory.positions)
    if (q.size() != static_cast<Eigen::Index>(t.joint_names.size()))
      bad("task " + j.at("index").dump() + ": a point has " + std::to_string(q.size()) + " positions for " +
          std::to_string(t.joint_names.size()) + " joint names");
  const json& g = j.at("gripper");
  t.opening_from = g.at("opening_from").get<double>();
  t.opening_to = g.at("opening_to").get<double>();
  t.width_from_m = g.at("width_from_m").get<double>();
  t.width_to_m = g.at("width_to_m").get<double>();
  t.start[0] = arm_state_from(j.at("start_state").at("move"), assembly);
  t.start[1] = arm_state_from(j.at("start_state").at("hold"), assembly);
  for (const auto& p : j.at("parts")) {
    PartPlacement pp;
    pp.part = part_from(p.at("id"), assembly);
    pp.place = place_from(p.at("place").get<std::string>());
    if (!p.at("arm").is_null()) pp.arm = arm_from(p.at("arm"));
    pp.pose = pose_from(p.at("pose"));
    t.parts.push_back(std::move(pp));
  }
  for (const auto& c : j.at("contacts"))
    t.contacts.push_back(
        {c.at("from").get<double>(), c.at("to").get<double>(), c.at("with").get<std::vector<std::string>>()});
  t.seed = j.at("seed").get<std::uint64_t>();
  t.buffered = j.at("buffered").get<bool>();
  return t;
}

}  // namespace

Pose Pose::from(const Eigen::Isometry3d& t) {
  Pose p;
  p.position = t.translation();
  p.rotation = Eigen::Quaterniond(t.linear()).normalized();
  if (p.rotation.w() < 0) p.rotation.coeffs() *= -1.0;  // one of the two equal quaternions, w ≥ 0
  return p;
}

Eigen::Isometry3d Pose::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation.normalized().toRotationMatrix();
  t.translation() = position;
  return t;
}

nlohmann::json motion_json(const MotionResult& r) {
  json tasks = json::array();
  for (std::size_t i = 0; i < r.tasks.size(); ++i) tasks.push_back(task_json(r.tasks[i], i));
  json out = {{"format", "tandem.motion/1"},
              {"status", to_string(r.status)},
              {"workcell", r.workcell},
              {"sample_rate_hz", r.sample_rate_hz},
              {"duration", r.duration_s},
              {"trapezoid_duration", r.trapezoid_duration_s},
              {"counters",
               {{"queries", r.counters.queries},
                {"validity_checks", r.counters.validity_checks},
                {"ik_calls", r.counters.ik_calls},
                {"collision_queries", r.counters.collision_queries}}},
              {"tasks", tasks}};
  if (!r.message.empty()) out["message"] = r.message;
  if (r.failure) {
    const MotionFailure& f = *r.failure;
    out["failure"] = {{"step", f.step},
                      {"arm", to_string(f.arm)},
                      {"kind", to_string(f.kind)},
                      {"part", optional_text(f.part)},
                      {"start", vec(f.start)},
                      {"goal", vec(f.goal)},
                      {"reason", f.reason}};
  }
  return out;
}

MotionResult motion_from_json(const nlohmann::json& doc, const Assembly& assembly) {
  if (!doc.is_object() || doc.value("format", "") != "tandem.motion/1")
    bad("expected format tandem.motion/1, got " +
        (doc.is_object() && doc.contains("format") ? doc.at("format").dump() : std::string("nothing")));
  try {
    MotionResult r;
    const auto status = parse_status(doc.at("status").get<std::string>());
    if (!status) bad("unknown status " + doc.at("status").dump());
    r.status = *status;
    r.message = doc.value("message", "");
    r.workcell = doc.at("workcell").get<std::string>();
    r.sample_rate_hz = doc.at("sample_rate_hz").get<double>();
    r.duration_s = doc.at("duration").get<double>();
    r.trapezoid_duration_s = doc.at("trapezoid_duration").get<double>();
    const json& c = doc.at("counters");
    r.counters.queries = c.at("queries").get<std::uint64_t>();
    r.counters.validity_checks = c.at("validity_checks").get<std::uint64_t>();
    r.counters.ik_calls = c.at("ik_calls").get<std::uint64_t>();
    r.counters.collision_queries = c.at("collision_queries").get<std::uint64_t>();
    for (const auto& t : doc.at("tasks")) r.tasks.push_back(task_from(t, assembly));
    if (doc.contains("failure")) {
      const json& f = doc.at("failure");
      MotionFailure mf;
      mf.step = f.at("step").get<int>();
      mf.arm = arm_from(f.at("arm"));
      mf.kind = kind_from(f.at("kind").get<std::string>());
      mf.part = part_from(f.at("part"), assembly);
      mf.start = vec_from(f.at("start"));
      mf.goal = vec_from(f.at("goal"));
      mf.reason = f.at("reason").get<std::string>();
      r.failure = std::move(mf);
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    bad(std::string("malformed document (") + e.what() + ")");
  }
}

}  // namespace tandem::planner

namespace tandem::planner {

nlohmann::json motion_summary(const nlohmann::json& doc) {
  const std::string status = doc.at("status").get<std::string>();
  if (status != "succeeded") return {{"text", "motion: " + status + ": " + doc.value("message", std::string())}};
  std::size_t arm_tasks = 0, handovers = 0;
  for (const auto& t : doc.at("tasks")) {
    arm_tasks += t.at("kind") != "gripper";
    handovers += t.at("kind") == "handover";
  }
  const double duration = doc.at("duration").get<double>(), trapezoid = doc.at("trapezoid_duration").get<double>();
  const std::string text = format(
      "motion: %zu tasks (%zu arm motions, %zu handovers), %.1f s time-optimal (%.1f s with per-segment "
      "trapezoids), %llu RRT-Connect queries",
      doc.at("tasks").size(), arm_tasks, handovers, duration, trapezoid,
      static_cast<unsigned long long>(doc.at("counters").at("queries").get<std::uint64_t>()));
  return {{"text", text},
          {"tasks", doc.at("tasks").size()},
          {"duration_s", duration},
          {"trapezoid_duration_s", trapezoid},
          {"sample_rate_hz", doc.at("sample_rate_hz")}};
}

}  // namespace tandem::planner
