#include "tandem/sim/verification.h"

#include <utility>

#include "tandem/planner/error.h"
#include "tandem/planner/json.h"

namespace tandem::sim {
namespace {

using nlohmann::json;
using planner::InputError;

constexpr const char* kFormat = kVerificationFormat;

// The numeric margins of a task by name, shared by the writer and the reader.
constexpr std::pair<const char*, double TaskReport::*> kTaskNumbers[] = {
    {"duration_s", &TaskReport::duration},
    {"payload_kg", &TaskReport::payload_kg},
    {"max_tracking_error_rad", &TaskReport::max_tracking_error},
    {"tracking_time_s", &TaskReport::tracking_time},
    {"max_torque_ratio", &TaskReport::max_torque_ratio},
    {"torque_time_s", &TaskReport::torque_time},
    {"max_velocity_ratio", &TaskReport::max_velocity_ratio},
    {"velocity_time_s", &TaskReport::velocity_time},
    {"first_contact_time_s", &TaskReport::first_contact_time}};
constexpr std::pair<const char*, int TaskReport::*> kTaskJoints[] = {{"tracking_joint", &TaskReport::tracking_joint},
                                                                     {"torque_joint", &TaskReport::torque_joint},
                                                                     {"velocity_joint", &TaskReport::velocity_joint}};

json task_json(const TaskReport& t) {
  json j = {{"index", t.index}, {"arm", t.arm},       {"kind", t.kind},
            {"pass", t.pass},   {"reason", t.reason}, {"samples", t.samples}};
  for (const auto& [name, field] : kTaskNumbers) j[name] = t.*field;
  // Joint indices into the arm's joints; −1 (none, e.g. an all-zero margin) is written as null.
  for (const auto& [name, field] : kTaskJoints) j[name] = t.*field < 0 ? json(nullptr) : json(t.*field);
  j["scene_checked"] = t.scene_checked;
  j["contacts_outside_windows"] = t.contacts_outside_windows;
  j["first_contact"] = t.first_contact.empty() ? json(nullptr) : json(t.first_contact);
  return j;
}

// The numbers of a part's stability by name, shared by the writer and the reader.
constexpr std::pair<const char*, double PartStability::*> kPartNumbers[] = {
    {"settle_m", &PartStability::settle_distance},   {"settle_rad", &PartStability::settle_rotation},
    {"drift_m", &PartStability::drift_distance},     {"drift_rad", &PartStability::drift_rotation},
    {"speed_m_per_s", &PartStability::speed},        {"angular_speed_rad_per_s", &PartStability::angular_speed}};

json step_json(std::size_t index, const StabilityReport& s) {
  json parts = json::array();
  for (const PartStability& p : s.parts) {
    json j = {{"id", p.id}, {"fixed", p.fixed}};
    for (const auto& [name, field] : kPartNumbers) j[name] = p.*field;
    j["rest_time_s"] = p.rest_time < 0 ? json(nullptr) : json(p.rest_time);
    j["failed"] = p.failed == StabilityBound::None ? json(nullptr) : json(to_string(p.failed));
    parts.push_back(std::move(j));
  }
  return {{"index", index},
          {"stable", s.stable},
          {"reason", s.reason},
          {"parts", parts},
          {"simulated_s", s.simulated},
          {"at_rest", s.at_rest},
          {"integrator_steps", s.steps}};
}

// Field access that reports "verification.json: tasks[2].pass: expected boolean, got ...".
template <class T>
T field(const json& j, const std::string& where, const char* key) {
  if (!j.is_object() || !j.contains(key))
    throw InputError("verification.json: " + where + ": field '" + key + "' missing");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw InputError("verification.json: " + where + "." + key + ": wrong type, got " + j.at(key).dump());
  }
}

const json& array_field(const json& j, const std::string& where, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_array())
    throw InputError("verification.json: " + where + (where.empty() ? "" : ".") + key + ": expected an array");
  return j.at(key);
}

}  // namespace

bool Verification::pass() const {
  for (const auto& t : tasks)
    if (!t.pass) return false;
  for (const auto& s : steps)
    if (!s.stable) return false;
  return true;
}

std::vector<std::string> Verification::failures() const {
  std::vector<std::string> out;
  for (const auto& t : tasks)
    if (!t.pass) out.push_back("task " + std::to_string(t.index) + " (" + t.arm + " arm, " + t.kind + "): " + t.reason);
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (!steps[i].stable) out.push_back("step " + std::to_string(i + 1) + ": " + steps[i].reason);  // 1-based, as printed
  return out;
}

nlohmann::json verification_json(const Verification& v) {
  json tasks = json::array(), steps = json::array();
  for (const auto& t : v.tasks) tasks.push_back(task_json(t));
  for (std::size_t i = 0; i < v.steps.size(); ++i) steps.push_back(step_json(i, v.steps[i]));
  return {{"format", kFormat}, {"verdict", v.pass() ? "pass" : "fail"}, {"tasks", tasks}, {"steps", steps}};
}

Verification verification_from_json(const nlohmann::json& doc) {
  planner::codec::check_format(doc, kFormat, "verification.json");
  Verification v;
  const json& tasks = array_field(doc, "", "tasks");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const json& j = tasks[i];
    const std::string where = "tasks[" + std::to_string(i) + "]";
    TaskReport t;
    t.index = field<std::size_t>(j, where, "index");
    t.arm = field<std::string>(j, where, "arm");
    t.kind = field<std::string>(j, where, "kind");
    t.pass = field<bool>(j, where, "pass");
    t.reason = field<std::string>(j, where, "reason");
    t.samples = field<std::size_t>(j, where, "samples");
    for (const auto& [name, f] : kTaskNumbers) t.*f = field<double>(j, where, name);
    for (const auto& [name, f] : kTaskJoints)
      t.*f = j.contains(name) && j.at(name).is_null() ? -1 : field<int>(j, where, name);
    t.scene_checked = field<std::size_t>(j, where, "scene_checked");
    t.contacts_outside_windows = field<std::size_t>(j, where, "contacts_outside_windows");
    if (!j.contains("first_contact"))
      throw InputError("verification.json: " + where + ": field 'first_contact' missing");
    if (!j.at("first_contact").is_null()) t.first_contact = field<std::string>(j, where, "first_contact");
    v.tasks.push_back(std::move(t));
  }
  const json& steps = array_field(doc, "", "steps");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const json& j = steps[i];
    const std::string where = "steps[" + std::to_string(i) + "]";
    if (field<std::size_t>(j, where, "index") != i)
      throw InputError("verification.json: " + where + ".index: expected " + std::to_string(i) + ", got " +
                       j.at("index").dump());
    StabilityReport s;
    s.stable = field<bool>(j, where, "stable");
    s.reason = field<std::string>(j, where, "reason");
    s.simulated = field<double>(j, where, "simulated_s");
    s.at_rest = field<bool>(j, where, "at_rest");
    s.steps = field<std::size_t>(j, where, "integrator_steps");
    const json& parts = array_field(j, where, "parts");
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const std::string pw = where + ".parts[" + std::to_string(k) + "]";
      const json& pj = parts[k];
      PartStability p;
      p.id = field<std::string>(pj, pw, "id");
      p.fixed = field<bool>(pj, pw, "fixed");
      for (const auto& [name, f] : kPartNumbers) p.*f = field<double>(pj, pw, name);
      p.rest_time = pj.contains("rest_time_s") && pj.at("rest_time_s").is_null() ? -1.0
                                                                                 : field<double>(pj, pw, "rest_time_s");
      p.failed = pj.contains("failed") && pj.at("failed").is_null()
                     ? StabilityBound::None
                     : parse_stability_bound(field<std::string>(pj, pw, "failed"), "verification.json: " + pw + ".failed");
      s.parts.push_back(std::move(p));
    }
    v.steps.push_back(std::move(s));
  }
  const std::string verdict = field<std::string>(doc, "document", "verdict");
  if (verdict != (v.pass() ? "pass" : "fail"))
    throw InputError("verification.json: verdict '" + verdict + "' contradicts its tasks and steps (expected '" +
                     (v.pass() ? "pass" : "fail") + "')");
  return v;
}

}  // namespace tandem::sim
