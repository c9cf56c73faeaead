#include "tandem/planner/json.h"

#include <fstream>

namespace tandem::planner::codec {

using nlohmann::json;

json point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

Eigen::Vector3d point_from(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(what + ": expected a point [x, y, z], got " + j.dump());
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

json vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Eigen::VectorXd vector_from(const json& j, const std::string& what) {
  if (!j.is_array()) throw InputError(what + ": expected an array of numbers, got " + j.dump());
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t k = 0; k < j.size(); ++k) {
    if (!j[k].is_number()) throw InputError(what + ": expected an array of numbers, got " + j.dump());
    v[static_cast<Eigen::Index>(k)] = j[k].get<double>();
  }
  return v;
}

json pose(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  const Eigen::Matrix3d& r = t.linear();
  json rotation = json::array();
  for (int i = 0; i < 3; ++i) rotation.push_back({r(i, 0), r(i, 1), r(i, 2)});
  return {
      {"position", point(t.translation())}, {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}, {"rotation", rotation}};
}

Eigen::Isometry3d pose_from(const json& j, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": expected a pose {position, quaternion_wxyz}, got " + j.dump());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = point_from(j.at("position"), what + " position");
  if (j.contains("rotation")) {
    const json& r = j.at("rotation");
    if (!r.is_array() || r.size() != 3) throw InputError(what + ": expected a 3×3 rotation, got " + r.dump());
    for (int i = 0; i < 3; ++i) t.linear().row(i) = point_from(r[i], what + " rotation row").transpose();
  } else {
    const json& q = j.at("quaternion_wxyz");
    if (!q.is_array() || q.size() != 4)
      throw InputError(what + ": expected quaternion_wxyz [w, x, y, z], got " + q.dump());
    t.linear() = Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>())
                     .normalized()
                     .toRotationMatrix();
  }
  return t;
}

Status status_from(const json& j, const std::string& what) {
  if (j.is_string())
    if (const auto s = parse_status(j.get<std::string>())) return *s;
  throw InputError(what + ": expected status succeeded, infeasible, failed or cancelled, got " + j.dump());
}

void check_format(const json& doc, const std::string& format, const std::string& what) {
  if (doc.is_object() && doc.contains("format") && doc["format"] == format) return;
  const std::string got = !doc.is_object()          ? doc.dump().substr(0, 80)
                          : !doc.contains("format") ? std::string("no format field")
                                                    : doc["format"].dump();
  throw FormatError(what + ": expected format " + format + ", got " + got);
}

std::string known_part(const Assembly& assembly, const json& j, const std::string& what, const std::string& where) {
  if (!j.is_string()) throw InputError(what + ": " + where + " expected a part id string, got " + j.dump());
  std::string id = j.get<std::string>();
  if (!assembly.find(id))
    throw InputError(what + ": " + where + " names part '" + id + "', which is not in the assembly");
  return id;
}

nlohmann::json read_json_file(const std::filesystem::path& file, const std::string& what) {
  const std::string name = (what.empty() ? "" : what + " ") + file.string();
  std::ifstream in(file);
  if (!in) throw InputError(name + ": cannot open the file for reading");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number such as 1e999
    throw InputError(name + ": not valid JSON (" + e.what() + ")");
  }
}

}  // namespace tandem::planner::codec
