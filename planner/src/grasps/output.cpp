// The tandem.grasps/1 document.
#include <Eigen/Geometry>

#include "tandem/planner/error.h"
#include "tandem/planner/grasps.h"

namespace tandem::planner {
namespace {

using nlohmann::json;

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
json point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

json pose(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return {{"position", point(t.translation())}, {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

json grasp_json(const Grasp& g, bool move) {
  json poses = json::array(), qs = json::array(), contacts = json::array();
  for (const auto& p : g.poses) poses.push_back(pose(p));
  for (const auto& q : g.q) qs.push_back(vec(q));
  for (const auto& c : g.contacts) contacts.push_back(point(c));
  json out = {{"id", g.id},           {"opening", g.ratio}, {"poses", poses},
              {"joints", qs},         {"retract", pose(g.retract)},
              {"retract_joints", vec(g.q_retract)}, {"contact_points", contacts}};
  if (move) out["parts_in_collision_move"] = g.collide_move;
  else out["parts_in_collision_hold"] = {{"fix", g.hold_fix}, {"move", g.hold_move}};
  return out;
}

}  // namespace

nlohmann::json grasps_json(const GraspResult& r) {
  json parts = json::array(), pairs = json::array();
  for (const PartGrasps& p : r.parts) {
    json move = json::array(), hold = json::array();
    for (const auto& g : p.move) move.push_back(grasp_json(g, true));
    for (const auto& g : p.hold) hold.push_back(grasp_json(g, false));
    parts.push_back({{"id", p.id},
                     {"antipodal_pairs", p.pairs},
                     {"candidates", p.candidates},
                     {"feasible_move", p.feasible_move},
                     {"feasible_hold", p.feasible_hold},
                     {"rejected_move", p.rejected_move},
                     {"rejected_hold", p.rejected_hold},
                     {"move", move},
                     {"hold", hold}});
  }
  for (const GraspPairs& g : r.pairs)
    pairs.push_back({{"move_part", g.move_part}, {"hold_part", g.hold_part}, {"count", g.ids.size()}, {"ids", g.ids}});
  json out = {{"format", "tandem.grasps/1"},
              {"status", r.status},
              {"workcell", r.workcell},
              {"parts", parts},
              {"pairs", pairs},
              {"counters",
               {{"candidates", r.counters.candidates},
                {"ik_calls", r.counters.ik_calls},
                {"collision_queries", r.counters.collision_queries},
                {"pair_checks", r.counters.pair_checks}}}};
  if (!r.message.empty()) out["message"] = r.message;
  return out;
}

namespace {

Eigen::VectorXd vec_from(const json& j) {
  const auto v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::Vector3d point_from(const json& j) {
  if (!j.is_array() || j.size() != 3) throw InputError("grasps.json: expected a point [x, y, z], got " + j.dump());
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

Eigen::Isometry3d pose_from(const json& j) {
  const auto& q = j.at("quaternion_wxyz");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                                  q.at(3).get<double>())
                   .normalized()
                   .toRotationMatrix();
  t.translation() = point_from(j.at("position"));
  return t;
}

Grasp grasp_from(const json& j, bool move) {
  Grasp g;
  g.id = j.at("id").get<int>();
  g.ratio = j.at("opening").get<double>();
  for (const auto& p : j.at("poses")) g.poses.push_back(pose_from(p));
  for (const auto& q : j.at("joints")) g.q.push_back(vec_from(q));
  g.retract = pose_from(j.at("retract"));
  g.q_retract = vec_from(j.at("retract_joints"));
  for (const auto& c : j.at("contact_points")) g.contacts.push_back(point_from(c));
  if (move) {
    g.collide_move = j.at("parts_in_collision_move").get<std::vector<std::string>>();
  } else {
    g.hold_fix = j.at("parts_in_collision_hold").at("fix").get<std::vector<std::string>>();
    g.hold_move = j.at("parts_in_collision_hold").at("move").get<std::vector<std::string>>();
  }
  return g;
}

}  // namespace

GraspResult grasps_from_json(const nlohmann::json& doc, const Assembly& assembly) {
  if (doc.value("format", "") != "tandem.grasps/1")
    throw InputError("grasps checkpoint: expected format tandem.grasps/1, got " + doc.value("format", "nothing"));
  try {
    GraspResult r;
    r.status = doc.at("status").get<std::string>();
    r.message = doc.value("message", "");
    r.workcell = doc.at("workcell").get<std::string>();
    for (const auto& p : doc.at("parts")) {
      PartGrasps pg;
      pg.id = p.at("id").get<std::string>();
      if (!assembly.find(pg.id)) throw InputError("grasps checkpoint: part '" + pg.id + "' is not in the assembly");
      pg.pairs = p.at("antipodal_pairs").get<std::uint64_t>();
      pg.candidates = p.at("candidates").get<std::uint64_t>();
      pg.feasible_move = p.at("feasible_move").get<std::uint64_t>();
      pg.feasible_hold = p.at("feasible_hold").get<std::uint64_t>();
      pg.rejected_move = p.at("rejected_move").get<std::map<std::string, std::uint64_t>>();
      pg.rejected_hold = p.at("rejected_hold").get<std::map<std::string, std::uint64_t>>();
      for (const auto& g : p.at("move")) pg.move.push_back(grasp_from(g, true));
      for (const auto& g : p.at("hold")) pg.hold.push_back(grasp_from(g, false));
      r.parts.push_back(std::move(pg));
    }
    for (const auto& p : doc.at("pairs")) {
      GraspPairs gp;
      gp.move_part = p.at("move_part").get<std::string>();
      gp.hold_part = p.at("hold_part").get<std::string>();
      gp.ids = p.at("ids").get<std::vector<std::pair<int, int>>>();
      r.pairs.push_back(std::move(gp));
    }
    const auto& c = doc.at("counters");
    r.counters.candidates = c.at("candidates").get<std::uint64_t>();
    r.counters.ik_calls = c.at("ik_calls").get<std::uint64_t>();
    r.counters.collision_queries = c.at("collision_queries").get<std::uint64_t>();
    r.counters.pair_checks = c.at("pair_checks").get<std::uint64_t>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("grasps checkpoint: malformed document (") + e.what() + ")");
  }
}

}  // namespace tandem::planner
