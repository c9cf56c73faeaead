// precedence.json (tandem.precedence/1) and precedence.dot.
#include <sstream>

#include "tandem/planner/precedence.h"

namespace tandem::planner {
namespace {
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

nlohmann::json precedence_json(const PrecedenceResult& r) {
  nlohmann::json j;
  j["format"] = "tandem.precedence/1";
  j["status"] = r.status;
  if (!r.message.empty()) j["message"] = r.message;
  j["base_part"] = r.base_part ? nlohmann::json(*r.base_part) : nlohmann::json(nullptr);
  j["detection_tolerance_m"] = r.allowance_tolerance_m;
  j["parts"] = nlohmann::json::array();
  for (const auto& p : r.parts) {
    nlohmann::json path = nlohmann::json::array();
    for (const auto& x : p.path) path.push_back(vec(x));
    j["parts"].push_back({{"id", p.id},
                          {"tier", p.tier},
                          {"direction", p.direction ? vec(*p.direction) : nlohmann::json(nullptr)},
                          {"distance_m", p.distance_m},
                          {"path", path}});
  }
  j["tiers"] = r.tiers;
  j["edges"] = nlohmann::json::array();
  for (const auto& e : r.edges) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& x : e.contact_points) points.push_back(vec(x));
    j["edges"].push_back({{"before", e.before}, {"after", e.after}, {"contact_points", points}});
  }
  j["contact_graph"] = nlohmann::json::array();
  for (const auto& [a, b] : r.contact_graph) j["contact_graph"].push_back({a, b});
  if (!r.blocked.empty()) {
    j["blocked"] = nlohmann::json::array();
    for (const auto& b : r.blocked)
      j["blocked"].push_back({{"id", b.id},
                              {"best_direction", vec(b.best_direction)},
                              {"free_travel_m", b.free_travel_m},
                              {"blocker", b.blocker}});
  }
  j["counters"] = {{"collision_queries", r.counters.collision_queries},
                   {"rays", r.counters.rays},
                   {"depth_queries", r.counters.depth_queries},
                   {"directions_checked", r.counters.directions_checked}};
  return j;
}

std::string precedence_dot(const PrecedenceResult& r) {
  auto quoted = [](const std::string& s) {
    std::string out = "\"";
    for (char c : s) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
    return out + "\"";
  };
  std::ostringstream o;
  o << "// precedence graph: an edge before -> after means 'before' is assembled first\n";
  o << "digraph precedence {\n  rankdir=BT;\n  node [shape=box];\n";
  for (const auto& p : r.parts) {
    std::ostringstream label;
    label.precision(3);
    label << p.id << "\\ntier " << p.tier;
    if (p.direction)
      label << "\\n(" << p.direction->x() << ", " << p.direction->y() << ", " << p.direction->z() << ") "
            << p.distance_m * 1e3 << " mm";
    else
      label << "\\nbase";
    o << "  " << quoted(p.id) << " [label=\"" << label.str() << "\"" << (p.direction ? "" : ", style=bold") << "];\n";
  }
  for (std::size_t t = 0; t < r.tiers.size(); ++t) {
    o << "  { rank=same;";
    for (const auto& id : r.tiers[t]) o << " " << quoted(id) << ";";
    o << " }\n";
  }
  for (const auto& e : r.edges) o << "  " << quoted(e.before) << " -> " << quoted(e.after) << ";\n";
  o << "}\n";
  return o.str();
}

}  // namespace tandem::planner
