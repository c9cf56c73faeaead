#include "tandem/planner/pipeline.h"

#include <assimp/version.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "tandem/planner/error.h"
#include "tandem/planner/workcell.h"

namespace tandem::planner {
namespace fs = std::filesystem;

namespace {
constexpr Stage kAll[] = {Stage::Load,    Stage::Precedence, Stage::Grasps, Stage::Sequence,
                          Stage::Fixture, Stage::Motion,     Stage::Verify};

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

void write_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw InputError(file.string() + ": cannot write the file");
  }
  fs::rename(tmp, file);
}
}  // namespace

const char* stage_name(Stage s) {
  switch (s) {
    case Stage::Load:
      return "load";
    case Stage::Precedence:
      return "precedence";
    case Stage::Grasps:
      return "grasps";
    case Stage::Sequence:
      return "sequence";
    case Stage::Fixture:
      return "fixture";
    case Stage::Motion:
      return "motion";
    case Stage::Verify:
      return "verify";
  }
  return "?";
}

const std::vector<Stage>& implemented_stages() {
  static const std::vector<Stage> s{Stage::Load, Stage::Precedence, Stage::Grasps, Stage::Sequence};
  return s;
}

Stage parse_stages(const std::string& list) {
  std::optional<Stage> last;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    bool found = false;
    for (Stage s : kAll)
      if (name == stage_name(s)) last = s, found = true;
    if (!found) {
      std::string known;
      for (Stage s : kAll) known += std::string(known.empty() ? "" : ", ") + stage_name(s);
      throw InputError("--stages: unknown stage '" + name + "', expected one of: " + known);
    }
  }
  if (!last) throw InputError("--stages: empty list, expected a stage name such as load");
  const auto& impl = implemented_stages();
  if (std::find(impl.begin(), impl.end(), *last) == impl.end()) {
    std::string names;
    for (Stage s : impl) names += std::string(names.empty() ? "" : ", ") + stage_name(s);
    throw InputError(std::string("--stages: stage '") + stage_name(*last) +
                     "' is not implemented in this version of tandem (implemented: " + names + ")");
  }
  return *last;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A stage's options with the job's seed: every random choice of a run derives from it.
template <class Options>
Options seeded(Options o, std::uint64_t seed) {
  o.seed = seed;
  return o;
}

/// Runs one stage, or reads it back from its checkpoint, and records its document and wall time. `compute` returns
/// the stage's typed result, `to_json` its document, `from_json` the typed result of a checkpointed document.
template <class T, class Compute, class ToJson, class FromJson>
void run_stage(Stage stage, const PlanOptions& options, PlanResult& r, std::optional<T>& out, ProgressSink& progress,
               Compute compute, ToJson to_json, FromJson from_json) {
  const std::string name = stage_name(stage);
  if (auto it = options.resume.find(stage); it != options.resume.end()) {
    out = from_json(it->second.output);
    r.documents[stage] = it->second.output;
    r.stage_seconds.emplace_back(name, it->second.seconds);
    r.resumed_stages.push_back(name);
    progress.progress(name, 1.0, "resumed from its checkpoint");
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    out = compute();
    const double seconds = seconds_since(t0);
    r.documents[stage] = to_json(*out);
    r.stage_seconds.emplace_back(name, seconds);
    if (options.on_stage_done) options.on_stage_done(stage, {r.documents[stage], seconds});
  }
  if (out->status != "succeeded") {
    r.status = out->status;
    r.error = name + ": " + out->message;
  }
}

}  // namespace

PlanResult run_plan(const fs::path& assembly_dir, const PlanOptions& options, Executor& executor,
                    const CancelToken& cancel, ProgressSink& progress) {
  PlanResult r;
  r.seed = options.seed;
  r.assembly_dir = assembly_dir;
  r.workcell = options.workcell;
  try {
    // The workcell is read first: an unknown name should not cost a full mesh load. Later stages use it.
    const Workcell workcell = load_workcell(options.workcell);
    r.workcell = workcell.name;
    progress.progress("load", 0.0, "reading meshes");
    const auto t0 = std::chrono::steady_clock::now();
    r.assembly = load_assembly(assembly_dir, options.load, executor, cancel);
    r.stage_seconds.emplace_back("load", seconds_since(t0));
    r.warnings = r.assembly->warnings;
    progress.progress("load", 1.0, std::to_string(r.assembly->parts.size()) + " parts");
    const Assembly& assembly = *r.assembly;
    const auto stop = [&](Stage s) { return options.until < s || r.status != "succeeded"; };
    if (!stop(Stage::Precedence))
      run_stage(
          Stage::Precedence, options, r, r.precedence, progress,
          [&] {
            return plan_precedence(assembly, seeded(options.precedence, options.seed), executor, cancel, progress);
          },
          precedence_json, [&](const nlohmann::json& d) { return precedence_from_json(d, assembly); });
    if (!stop(Stage::Grasps))
      run_stage(
          Stage::Grasps, options, r, r.grasps, progress,
          [&] {
            return plan_grasps(assembly, *r.precedence, workcell, seeded(options.grasps, options.seed), executor,
                               cancel, progress);
          },
          grasps_json, [&](const nlohmann::json& d) { return grasps_from_json(d, assembly); });
    if (!stop(Stage::Sequence))
      run_stage(
          Stage::Sequence, options, r, r.sequence, progress,
          [&] {
            return plan_sequence(assembly, *r.precedence, *r.grasps, workcell, seeded(options.sequence, options.seed),
                                 executor, cancel, progress);
          },
          sequence_json, [&](const nlohmann::json& d) { return sequence_from_json(d, assembly); });
  } catch (const InputError& e) {
    r.status = "failed";
    r.error = e.what();
    r.assembly.reset();
  } catch (const Cancelled&) {
    r.status = "cancelled";
    r.error = "cancelled";
  }
  return r;
}

nlohmann::json report_json(const PlanResult& r) {
  nlohmann::json j;
  j["format"] = "tandem.report/1";
  j["status"] = r.status;
  if (!r.error.empty()) j["error"] = r.error;
  j["seed"] = r.seed;
  j["versions"] = {{"tandem", TANDEM_VERSION},
                   {"assimp", std::to_string(aiGetVersionMajor()) + "." + std::to_string(aiGetVersionMinor()) + "." +
                                  std::to_string(aiGetVersionPatch())}};
  j["input"] = {{"assembly_dir", r.assembly_dir.string()}, {"workcell", r.workcell}};
  j["stages"] = nlohmann::json::array();
  for (const auto& [name, s] : r.stage_seconds) {
    nlohmann::json stage = {{"name", name}, {"seconds", s}};
    if (std::find(r.resumed_stages.begin(), r.resumed_stages.end(), name) != r.resumed_stages.end())
      stage["resumed"] = true;
    for (const auto& [stage_id, doc] : r.documents)
      if (name == stage_name(stage_id) && doc.contains("counters")) stage["counters"] = doc["counters"];
    j["stages"].push_back(stage);
  }
  // The objective of the plan, f3 in centimetres as sequence.json and the paper report it.
  if (auto it = r.documents.find(Stage::Sequence);
      it != r.documents.end() && !it->second.value("objective", nlohmann::json()).is_null())
    j["objective"] = it->second["objective"];
  j["parts"] = nlohmann::json::array();
  j["contacts"] = nlohmann::json::array();
  if (r.assembly) {
    const Assembly& a = *r.assembly;
    j["input"]["unit"] = unit_name(a.unit);
    j["input"]["unit_source"] = a.unit_source;
    j["input"]["contact_eps_m"] = a.contact_eps_m;
    if (a.base_part) j["input"]["base_part"] = *a.base_part;
    for (const auto& p : a.parts) {
      j["parts"].push_back({{"id", p.id},
                            {"file", p.file.filename().string()},
                            {"vertices", p.mesh.vertices.size()},
                            {"triangles", p.mesh.faces.size()},
                            {"volume_m3", p.stats.volume},
                            {"area_m2", p.stats.area},
                            {"surface_centroid", vec(p.stats.surface_centroid)},
                            {"volume_centroid", vec(p.stats.volume_centroid)},
                            {"bbox_min", vec(p.stats.aabb.min)},
                            {"bbox_max", vec(p.stats.aabb.max)}});
    }
    for (const auto& c : a.contacts)
      j["contacts"].push_back({{"a", c.a}, {"b", c.b}, {"penetration_m", c.penetration_m}});
    nlohmann::json load_timings = nlohmann::json::object();
    for (const auto& [name, s] : a.timings) load_timings[name] = s;
    j["load_timings"] = load_timings;
  }
  j["warnings"] = r.warnings;
  return j;
}

void write_artifacts(const PlanResult& result, const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out.string() + ": cannot create the output folder (" + ec.message() + ")");
  for (const auto& [stage, doc] : result.documents)
    write_atomically(out / (std::string(stage_name(stage)) + ".json"), doc.dump(2) + "\n");
  if (result.precedence) write_atomically(out / "precedence.dot", precedence_dot(*result.precedence));
  write_atomically(out / "report.json", report_json(result).dump(2) + "\n");
}

}  // namespace tandem::planner
