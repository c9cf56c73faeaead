// The tandem.sequence/1 document. f3 is written in centimetres, as the paper's Table 2 reports it, next to its
// exact metre value: a checkpoint reads the metres back, so writing it again reproduces the document bit for bit.
#include <utility>

#include "tandem/planner/format.h"
#include "tandem/planner/json.h"
#include "tandem/planner/sequence.h"

namespace tandem::planner {
namespace {

using nlohmann::json;

constexpr double kCmPerM = 100.0;
constexpr const char* kWhat = "sequence checkpoint";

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

// `assembly_order`: the plan's steps, which carry the handover flag (a partial disassembly does not).
json step_json(const SequenceStep& s, bool assembly_order) {
  json j = {{"move_part", s.move_part},   {"hold_part", s.hold_part}, {"move_grasp", s.move_grasp},
            {"hold_grasp", s.hold_grasp}, {"stable", s.stable},       {"switch", s.switched},
            {"f3", s.f3_m * kCmPerM},     {"f3_m", s.f3_m},           {"f4", s.f4}};
  if (assembly_order) j["handover"] = s.handover;
  return j;
}

json steps_json(const std::vector<SequenceStep>& steps, bool assembly_order) {
  json out = json::array();
  for (const auto& s : steps) out.push_back(step_json(s, assembly_order));
  return out;
}

// Reads an f3 pair; the centimetre value must be the one this writer derives from the metres.
double f3_from(const json& j, const char* where) {
  const double m = j.at("f3_m").get<double>();
  if (j.at("f3").get<double>() != m * kCmPerM)
    throw InputError(std::string(kWhat) + ": " + where + " has f3 " + j.at("f3").dump() +
                     " cm, expected f3_m × 100 = " + json(m * kCmPerM).dump());
  return m;
}

}  // namespace

nlohmann::json sequence_json(const SequenceResult& r) {
  json out = {{"format", "tandem.sequence/1"},
              {"status", to_string(r.status)},
              {"f3_unit", "cm"},
              {"steps", steps_json(r.steps, true)}};
  if (!r.message.empty()) out["message"] = r.message;
  out["objective"] = r.status == Status::Succeeded ? json{{"f1", r.objective.f1},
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
  if (!r.partial_disassembly.empty()) out["partial_disassembly"] = steps_json(r.partial_disassembly, false);
  if (!r.remaining.empty()) out["remaining"] = r.remaining;
  if (!r.blocked.empty()) {
    out["blocked"] = json::array();
    for (const auto& b : r.blocked)
      out["blocked"].push_back({{"part", b.part}, {"constraint", b.constraint}, {"detail", b.detail}});
  }
  return out;
}

SequenceResult sequence_from_json(const nlohmann::json& doc, const Assembly& assembly) {
  codec::check_format(doc, "tandem.sequence/1", kWhat);
  auto known = [&](const json& j, const char* where) { return codec::known_part(assembly, j, kWhat, where); };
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
  return codec::read_document(kWhat, [&] {
    SequenceResult r;
    r.status = codec::status_from(doc.at("status"), kWhat);
    r.message = doc.value("message", "");
    if (doc.at("f3_unit").get<std::string>() != "cm")
      throw InputError(std::string(kWhat) + ": expected f3_unit cm, got " + doc.at("f3_unit").dump());
    r.steps = steps_from(doc.at("steps"), "a step");
    // The handover flag follows from the steps; a document whose flags disagree was not written by this stage.
    mark_handovers(r.steps);
    for (std::size_t k = 0; k < r.steps.size(); ++k)
      if (doc.at("steps")[k].at("handover").get<bool>() != r.steps[k].handover)
        throw InputError(std::string(kWhat) + ": step " + std::to_string(k + 1) + " has handover " +
                         doc.at("steps")[k].at("handover").dump() + ", expected " +
                         (r.steps[k].handover ? "true (the next step holds its move part)"
                                              : "false (the next step does not hold its move part)"));
    const json& o = doc.at("objective");
    if (o.is_null() != (r.status != Status::Succeeded))
      throw InputError(std::string(kWhat) + ": status " + to_string(r.status) + " with objective " + o.dump() +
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
    return r;
  });
}

}  // namespace tandem::planner

namespace tandem::planner {

nlohmann::json sequence_summary(const nlohmann::json& doc) {
  json steps = json::array();
  for (const auto& s : doc.at("steps"))
    steps.push_back({{"move_part", s.at("move_part")},
                     {"hold_part", s.at("hold_part")},
                     {"move_grasp", s.at("move_grasp")},
                     {"hold_grasp", s.at("hold_grasp")},
                     {"handover", s.value("handover", false)}});
  std::string text;
  const auto& all = doc.at("steps");
  if (doc.at("status") == "succeeded" && !all.empty()) {
    text += format("plan (assembly order): place %s first, held by the hold arm\n",
                   all.front().at("hold_part").get<std::string>().c_str());
    for (std::size_t k = 0; k < all.size(); ++k) {
      const auto& s = all[k];
      std::string then;  // the hold arm regrasps between this step and the next
      if (s.value("handover", false))
        then = "; then the hold arm takes " + s.at("move_part").get<std::string>() + " from the move arm (handover)";
      else if (k + 1 < all.size() &&
               (all[k + 1].at("hold_part") != s.at("hold_part") || all[k + 1].at("hold_grasp") != s.at("hold_grasp")))
        then = "; then the hold arm regrasps " + all[k + 1].at("hold_part").get<std::string>();
      text += format("  %2zu. insert %s (move grasp %d) holding %s (hold grasp %d)%s%s\n", k + 1,
                     s.at("move_part").get<std::string>().c_str(), s.at("move_grasp").get<int>(),
                     s.at("hold_part").get<std::string>().c_str(), s.at("hold_grasp").get<int>(),
                     s.at("stable").get<bool>() ? ", supportive" : "", then.c_str());
    }
    const auto& o = doc.at("objective");
    text += format("objective: f1 %d supportive holds, f2 %d hold grasps taken, f3 %.3f cm, f4 %.1f\n",
                   o.at("f1").get<int>(), o.at("f2").get<int>(), o.at("f3").get<double>(), o.at("f4").get<double>());
  }
  return {{"text", text},
          {"steps", steps},
          {"objective", doc.at("objective")},
          {"random_baseline", doc.at("random_baseline")}};
}

}  // namespace tandem::planner
