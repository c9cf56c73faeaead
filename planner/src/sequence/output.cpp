// The tandem.sequence/1 document. f3 is written in centimetres, as the paper's Table 2 reports it, next to its
// exact metre value: a checkpoint reads the metres back, so writing it again reproduces the document bit for bit.
#include <utility>

#include "tandem/planner/error.h"
#include "tandem/planner/sequence.h"

namespace tandem::planner {
namespace {

using nlohmann::json;

constexpr double kCmPerM = 100.0;

// The counters by name, for the writer and the reader alike.
constexpr std::pair<const char*, std::uint64_t SequenceCounters::*> kCounts[] = {
    {"move_states", &SequenceCounters::move_states},
    {"hold_states", &SequenceCounters::hold_states},
    {"move_nodes", &SequenceCounters::move_nodes},
    {"hold_nodes", &SequenceCounters::hold_nodes},
    {"edges", &SequenceCounters::edges},
    {"valid_checks", &SequenceCounters::valid_checks}};
constexpr std::pair<const char*, double SequenceCounters::*> kTotals[] = {
    {"part_sequences", &SequenceCounters::part_sequences}, {"grasp_sequences", &SequenceCounters::grasp_sequences}};

json step_json(const SequenceStep& s) {
  return {{"move_part", s.move_part},   {"hold_part", s.hold_part}, {"move_grasp", s.move_grasp},
          {"hold_grasp", s.hold_grasp}, {"stable", s.stable},       {"switch", s.switched},
          {"f3", s.f3_m * kCmPerM},     {"f3_m", s.f3_m},           {"f4", s.f4}};
}

json steps_json(const std::vector<SequenceStep>& steps) {
  json out = json::array();
  for (const auto& s : steps) out.push_back(step_json(s));
  return out;
}

// Reads an f3 pair; the centimetre value must be the one this writer derives from the metres.
double f3_from(const json& j, const char* where) {
  const double m = j.at("f3_m").get<double>();
  if (j.at("f3").get<double>() != m * kCmPerM)
    throw InputError(std::string("sequence checkpoint: ") + where + " has f3 " + j.at("f3").dump() +
                     " cm, expected f3_m × 100 = " + json(m * kCmPerM).dump());
  return m;
}

}  // namespace

nlohmann::json sequence_json(const SequenceResult& r) {
  json out = {{"format", "tandem.sequence/1"}, {"status", r.status}, {"f3_unit", "cm"}, {"steps", steps_json(r.steps)}};
  if (!r.message.empty()) out["message"] = r.message;
  out["objective"] = r.status == "succeeded" ? json{{"f1", r.objective.f1},
                                                    {"f2", r.objective.f2},
                                                    {"f3", r.objective.f3_m * kCmPerM},
                                                    {"f3_m", r.objective.f3_m},
                                                    {"f4", r.objective.f4}}
                                             : json(nullptr);
  if (r.random_baseline) {
    const BaselineObjective& b = *r.random_baseline;
    out["random_baseline"] = {{"f1", b.f1}, {"f2", b.f2},           {"f3", b.f3_m * kCmPerM}, {"f3_m", b.f3_m},
                              {"f4", b.f4}, {"samples", b.samples}, {"draws", b.draws}};
  } else {
    out["random_baseline"] = nullptr;
  }
  out["counters"] = json::object();
  for (const auto& [name, field] : kCounts) out["counters"][name] = r.counters.*field;
  for (const auto& [name, field] : kTotals) out["counters"][name] = r.counters.*field;
  if (!r.partial_disassembly.empty()) out["partial_disassembly"] = steps_json(r.partial_disassembly);
  if (!r.remaining.empty()) out["remaining"] = r.remaining;
  if (!r.blocked.empty()) {
    out["blocked"] = json::array();
    for (const auto& b : r.blocked)
      out["blocked"].push_back({{"part", b.part}, {"constraint", b.constraint}, {"detail", b.detail}});
  }
  return out;
}

SequenceResult sequence_from_json(const nlohmann::json& doc, const Assembly& assembly) {
  if (!doc.is_object() || doc.value("format", "") != "tandem.sequence/1")
    throw InputError("sequence checkpoint: expected format tandem.sequence/1, got " +
                     (doc.is_object() ? doc.value("format", "nothing") : doc.dump()));
  auto known = [&](const json& j, const char* where) {
    const std::string id = j.get<std::string>();
    if (!assembly.find(id))
      throw InputError(std::string("sequence checkpoint: ") + where + " names part '" + id +
                       "', which is not in the assembly");
    return id;
  };
  auto steps_from = [&](const json& arr, const char* where) {
    std::vector<SequenceStep> out;
    for (const auto& s : arr) {
      SequenceStep st;
      st.move_part = known(s.at("move_part"), where);
      st.hold_part = known(s.at("hold_part"), where);
      st.move_grasp = s.at("move_grasp").get<int>();
      st.hold_grasp = s.at("hold_grasp").get<int>();
      st.stable = s.at("stable").get<bool>();
      st.switched = s.at("switch").get<bool>();
      st.f3_m = f3_from(s, where);
      st.f4 = s.at("f4").get<double>();
      out.push_back(std::move(st));
    }
    return out;
  };
  SequenceResult r;
  try {
    r.status = doc.at("status").get<std::string>();
    r.message = doc.value("message", "");
    if (doc.at("f3_unit").get<std::string>() != "cm")
      throw InputError("sequence checkpoint: expected f3_unit cm, got " + doc.at("f3_unit").dump());
    r.steps = steps_from(doc.at("steps"), "a step");
    const json& o = doc.at("objective");
    if (o.is_null() != (r.status != "succeeded"))
      throw InputError("sequence checkpoint: status " + r.status + " with objective " + o.dump() +
                       " (expected an objective exactly when succeeded)");
    if (!o.is_null()) {
      r.objective.f1 = o.at("f1").get<int>();
      r.objective.f2 = o.at("f2").get<int>();
      r.objective.f3_m = f3_from(o, "the objective");
      r.objective.f4 = o.at("f4").get<double>();
    }
    if (const json& b = doc.at("random_baseline"); !b.is_null()) {
      BaselineObjective base;
      base.f1 = b.at("f1").get<double>();
      base.f2 = b.at("f2").get<double>();
      base.f3_m = f3_from(b, "the random baseline");
      base.f4 = b.at("f4").get<double>();
      base.samples = b.at("samples").get<std::size_t>();
      base.draws = b.at("draws").get<std::size_t>();
      r.random_baseline = base;
    }
    const json& c = doc.at("counters");
    for (const auto& [name, field] : kCounts) r.counters.*field = c.at(name).get<std::uint64_t>();
    for (const auto& [name, field] : kTotals) r.counters.*field = c.at(name).get<double>();
    if (doc.contains("partial_disassembly"))
      r.partial_disassembly = steps_from(doc.at("partial_disassembly"), "the partial disassembly");
    if (doc.contains("remaining"))
      for (const auto& p : doc.at("remaining")) r.remaining.push_back(known(p, "remaining"));
    if (doc.contains("blocked"))
      for (const auto& b : doc.at("blocked"))
        r.blocked.push_back(
            {known(b.at("part"), "blocked"), b.at("constraint").get<std::string>(), b.at("detail").get<std::string>()});
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("sequence checkpoint: malformed document (") + e.what() + ")");
  }
  return r;
}

}  // namespace tandem::planner
