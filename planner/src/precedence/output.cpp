// precedence.json (tandem.precedence/1) and precedence.dot.
#include <sstream>

#include "tandem/planner/error.h"
#include "tandem/planner/precedence.h"

namespace tandem::planner {
namespace {
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Vector3d to_vec(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}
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

PrecedenceResult precedence_from_json(const nlohmann::json& j, const Assembly& assembly) {
  auto known = [&](const std::string& id, const char* where) {
    if (!assembly.find(id))
      throw InputError(std::string("precedence checkpoint: ") + where + " names part '" + id +
                       "', which is not in the assembly");
    return id;
  };
  if (j.value("format", "") != "tandem.precedence/1")
    throw InputError("precedence checkpoint: expected format tandem.precedence/1, got " + j.value("format", "none"));
  PrecedenceResult r;
  try {
    r.status = j.at("status").get<std::string>();
    r.message = j.value("message", "");
    if (!j.at("base_part").is_null()) r.base_part = known(j.at("base_part").get<std::string>(), "base_part");
    r.allowance_tolerance_m = j.at("detection_tolerance_m").get<double>();
    for (const auto& p : j.at("parts")) {
      PartMotion m;
      m.id = known(p.at("id").get<std::string>(), "parts");
      m.tier = p.at("tier").get<int>();
      if (!p.at("direction").is_null()) m.direction = to_vec(p.at("direction"));
      m.distance_m = p.at("distance_m").get<double>();
      for (const auto& x : p.at("path")) m.path.push_back(to_vec(x));
      r.parts.push_back(std::move(m));
    }
    r.tiers = j.at("tiers").get<std::vector<std::vector<std::string>>>();
    for (const auto& e : j.at("edges")) {
      PrecedenceEdge edge{known(e.at("before").get<std::string>(), "edges"),
                          known(e.at("after").get<std::string>(), "edges"), {}};
      for (const auto& x : e.at("contact_points")) edge.contact_points.push_back(to_vec(x));
      r.edges.push_back(std::move(edge));
    }
    for (const auto& c : j.at("contact_graph")) r.contact_graph.emplace_back(c.at(0), c.at(1));
    if (j.contains("blocked"))
      for (const auto& b : j.at("blocked"))
        r.blocked.push_back({known(b.at("id").get<std::string>(), "blocked"), to_vec(b.at("best_direction")),
                             b.at("free_travel_m").get<double>(), b.at("blocker").get<std::string>()});
    const auto& c = j.at("counters");
    r.counters = {c.at("collision_queries").get<std::uint64_t>(), c.at("rays").get<std::uint64_t>(),
                  c.at("depth_queries").get<std::uint64_t>(), c.at("directions_checked").get<std::uint64_t>()};
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("precedence checkpoint: malformed document (") + e.what() + ")");
  }
  return r;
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
