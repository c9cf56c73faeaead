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
constexpr Stage kAll[] = {Stage::Load, Stage::Precedence, Stage::Grasps, Stage::Sequence,
                          Stage::Fixture, Stage::Motion, Stage::Verify};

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
    case Stage::Load: return "load";
    case Stage::Precedence: return "precedence";
    case Stage::Grasps: return "grasps";
    case Stage::Sequence: return "sequence";
    case Stage::Fixture: return "fixture";
    case Stage::Motion: return "motion";
    case Stage::Verify: return "verify";
  }
  return "?";
}

const std::vector<Stage>& implemented_stages() {
  static const std::vector<Stage> s{Stage::Load, Stage::Precedence};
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
    r.stage_seconds.emplace_back("load", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    r.warnings = r.assembly->warnings;
    progress.progress("load", 1.0, std::to_string(r.assembly->parts.size()) + " parts");
    if (options.until >= Stage::Precedence) {
      if (auto it = options.resume.find(Stage::Precedence); it != options.resume.end()) {
        r.precedence = precedence_from_json(it->second.output, *r.assembly);
        r.stage_seconds.emplace_back("precedence", it->second.seconds);
        r.resumed_stages.push_back("precedence");
        progress.progress("precedence", 1.0, "resumed from its checkpoint");
      } else {
        const auto t1 = std::chrono::steady_clock::now();
        PrecedenceOptions popt = options.precedence;
        popt.seed = options.seed;
        r.precedence = plan_precedence(*r.assembly, popt, executor, cancel, progress);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        r.stage_seconds.emplace_back("precedence", seconds);
        if (options.on_stage_done) options.on_stage_done(Stage::Precedence, {precedence_json(*r.precedence), seconds});
      }
      if (r.precedence->status != "succeeded") {
        r.status = r.precedence->status;
        r.error = "precedence: " + r.precedence->message;
      }
    }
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
    if (name == "precedence" && r.precedence) stage["counters"] = precedence_json(*r.precedence)["counters"];
    j["stages"].push_back(stage);
  }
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
    for (const auto& c : a.contacts) j["contacts"].push_back({{"a", c.a}, {"b", c.b}, {"penetration_m", c.penetration_m}});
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
  if (result.precedence) {
    write_atomically(out / "precedence.json", precedence_json(*result.precedence).dump(2) + "\n");
    write_atomically(out / "precedence.dot", precedence_dot(*result.precedence));
  }
  write_atomically(out / "report.json", report_json(result).dump(2) + "\n");
}

}  // namespace tandem::planner
