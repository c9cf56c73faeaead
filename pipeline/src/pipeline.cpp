#include "tandem/pipeline/pipeline.h"

#include <assimp/version.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>

#include "stages.h"
#include "tandem/planner/error.h"
#include "tandem/planner/json.h"
#include "tandem/planner/clock.h"

namespace tandem::pipeline {
namespace fs = std::filesystem;
using planner::InputError;
using planner::seconds_since;

// ---------------------------------------------------------------------------------------------------------------
// Registry and context

Registry& Registry::instance() {
  static Registry* registry = [] {
    auto* r = new Registry;  // never destroyed: Registration objects of other TUs may outlive any static
    register_builtin_stages(*r);
    return r;
  }();
  return *registry;
}

void Registry::add(std::shared_ptr<const Stage> stage) {
  static const std::regex name_rule("[a-z0-9_]+");
  const std::string& name = stage->name();
  if (!std::regex_match(name, name_rule) || name == kLoad)
    throw std::logic_error("pipeline: stage name '" + name + "' is reserved or not of the form [a-z0-9_]+");
  if (find(name)) throw std::logic_error("pipeline: a stage named '" + name + "' is registered already");
  for (const auto& need : stage->needs())
    if (need != kLoad && !find(need))
      throw std::logic_error("pipeline: stage '" + name + "' needs '" + need + "', which is not registered before it");
  stages_.push_back(std::move(stage));
}

const Stage* Registry::find(const std::string& name) const {
  for (const auto& s : stages_)
    if (s->name() == name) return s.get();
  return nullptr;
}

const std::any& Context::result(const std::string& stage) const {
  const auto it = results_.find(stage);
  if (it == results_.end())
    throw std::logic_error("pipeline: the result of stage '" + stage + "' was read before that stage ran");
  return it->second;
}

const StageRun* PlanResult::stage(const std::string& name) const {
  for (const auto& s : stages)
    if (s.name == name) return &s;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------------------------
// Stage selection

namespace {
// Stages of the design that this build may not have yet: named in the error, so a request for one is told that it
// is not implemented rather than unknown.
constexpr const char* kDesignStages[] = {"precedence", "grasps", "sequence", "fixture", "motion", "insertion", "verify"};

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

std::vector<std::string> stage_names() {
  std::vector<std::string> names{kLoad};
  for (const auto& s : Registry::instance().stages()) names.push_back(s->name());
  return names;
}

namespace {
// The stages that take stage_options (every registered one; load takes none), for errors.
std::string known_stages() {
  std::vector<std::string> names = stage_names();
  names.erase(names.begin());
  return joined(names);
}
}  // namespace

std::string parse_until(const std::string& list) {
  const std::vector<std::string> known = stage_names();
  std::string last;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      if (std::find(std::begin(kDesignStages), std::end(kDesignStages), name) != std::end(kDesignStages))
        throw InputError("--stages: stage '" + name +
                         "' is not implemented in this version of tandem (implemented: " + joined(known) + ")");
      throw InputError("--stages: unknown stage '" + name + "', expected one of: " + joined(known));
    }
    last = name;
  }
  if (last.empty()) throw InputError("--stages: empty list, expected a stage name such as load");
  return last;
}

std::vector<const Stage*> stages_until(const std::string& until) {
  const Registry& registry = Registry::instance();
  std::vector<const Stage*> out;
  if (until.empty()) {
    for (const auto& s : registry.stages()) out.push_back(s.get());
    return out;
  }
  if (until == kLoad) return out;
  const Stage* last = registry.find(parse_until(until));
  // `until` and everything it needs, transitively, in registry order (every need is registered before its user).
  std::vector<const Stage*> wanted{last};
  for (std::size_t k = 0; k < wanted.size(); ++k)
    for (const auto& need : wanted[k]->needs())
      if (const Stage* s = registry.find(need); s && std::find(wanted.begin(), wanted.end(), s) == wanted.end())
        wanted.push_back(s);
  for (const auto& s : registry.stages())
    if (std::find(wanted.begin(), wanted.end(), s.get()) != wanted.end()) out.push_back(s.get());
  return out;
}

void parse_stage_option(const std::string& option, nlohmann::json& into) {
  const std::size_t dot = option.find('.'), eq = option.find('=');
  if (dot == std::string::npos || eq == std::string::npos || dot == 0 || eq < dot + 2)
    throw InputError("--option '" + option + "': expected STAGE.KEY=VALUE (for example insertion.train_insertion=200000)");
  const std::string stage = option.substr(0, dot), key = option.substr(dot + 1, eq - dot - 1),
                    text = option.substr(eq + 1);
  if (!Registry::instance().find(stage))
    throw InputError("--option '" + option + "': unknown stage '" + stage + "', expected one of: " + known_stages());
  nlohmann::json value = nlohmann::json::parse(text, nullptr, false);
  if (value.is_discarded()) value = text;
  into[stage][key] = std::move(value);
}

PlanOptions plan_options(const PlanRequest& request) {
  PlanOptions o;
  for (const std::string& option : request.options) parse_stage_option(option, o.load.stage_options);
  o.workcell = request.workcell;
  o.seed = request.seed;
  o.load.max_parts = request.max_parts;
  o.load.max_triangles = request.max_triangles;
  o.load.repair = request.repair;
  if (!request.unit.empty()) o.load.unit = planner::parse_unit(request.unit, request.unit_field);
  if (!request.stages.empty()) o.until = parse_until(request.stages);
  return o;
}

// ---------------------------------------------------------------------------------------------------------------
// Running

namespace {

/// After a run the context outlives the caller's executor: later reads (writing files) run serially.
planner::Executor& idle_executor() {
  static planner::SerialExecutor serial;
  return serial;
}

StageRun record(const Stage& stage, Context& context, std::any result, double seconds, bool resumed) {
  StageRun run;
  run.name = stage.name();
  run.seconds = seconds;
  run.resumed = resumed;
  run.outcome = stage.outcome(result);
  run.document = stage.to_json(result);
  run.summary = stage.summary(run.document);
  context.put(stage.name(), std::move(result));
  return run;
}

}  // namespace

StageRun run_stage(const std::string& name, Context& context, const planner::CancelToken& cancel,
                   planner::ProgressSink& progress) {
  const Stage* stage = Registry::instance().find(name);
  if (!stage) throw std::logic_error("pipeline: no stage named '" + name + "' is registered");
  progress.progress(name, 0.0, "started");  // every stage shows up in the status, whether it reports or not
  const auto t0 = std::chrono::steady_clock::now();
  std::any result = stage->run(context, cancel, progress);
  return record(*stage, context, std::move(result), seconds_since(t0), false);
}

namespace {

/// The registered stages of `plan` on a loaded assembly, into `r` (whose context this creates).
void run_stages(PlanResult& r, std::shared_ptr<const planner::Assembly> assembly,
                std::shared_ptr<const planner::Workcell> workcell, const std::vector<const Stage*>& plan,
                const PlanOptions& options, planner::Executor& executor, const planner::CancelToken& cancel,
                planner::ProgressSink& progress) {
  // Every stage a request gives options to is one, and takes those keys: a misspelt name is refused before any
  // planning.
  for (const auto& [name, values] : assembly->stage_options.items()) {
    const Stage* stage = Registry::instance().find(name);
    if (!stage) throw InputError("stage_options: unknown stage '" + name + "', expected one of: " + known_stages());
    const auto& keys = stage->option_keys();
    for (const auto& [key, value] : values.items())
      if (std::find(keys.begin(), keys.end(), key) == keys.end())
        throw InputError("stage_options." + name + ": unknown option '" + key + "', expected " +
                         (keys.empty() ? std::string("none (the stage takes no options)") : joined(keys)));
  }
  r.context =
      std::make_shared<Context>(std::move(assembly), std::move(workcell), options.seed, options.stages, executor);
  r.context->set_work_dir(options.work_dir);
  for (const Stage* stage : plan) {
    const std::string& name = stage->name();
    std::any resumed;
    if (auto it = options.resume.find(name); it != options.resume.end()) {
      try {
        resumed = stage->from_json(it->second.document, *r.context);
      } catch (const planner::FormatError& e) {
        // A checkpoint of another document format (written before an upgrade) is run again, not misread; any other
        // fault in a checkpoint (another assembly's parts) fails the job by name.
        progress.progress(name, 0.0, std::string("its checkpoint is not readable (") + e.what() + "): running again");
      }
    }
    if (resumed.has_value()) {
      const auto& checkpoint = options.resume.at(name);
      r.stages.push_back(record(*stage, *r.context, std::move(resumed), checkpoint.seconds, true));
      // The checkpointed document is the artifact, byte for byte, whatever to_json would now write.
      r.stages.back().document = checkpoint.document;
      progress.progress(name, 1.0, "resumed from its checkpoint");
    } else {
      r.stages.push_back(run_stage(name, *r.context, cancel, progress));
      if (options.on_stage_done) options.on_stage_done(name, {r.stages.back().document, r.stages.back().seconds});
    }
    const Outcome& outcome = r.stages.back().outcome;
    if (!outcome.succeeded()) {
      r.status = outcome.status;
      r.error = name + ": " + outcome.message;
      return;
    }
  }
}

/// Runs `body` and turns bad input and cancellation into the result's status, as run_plan promises.
template <class Body>
void guarded(PlanResult& r, Body&& body) {
  try {
    body();
  } catch (const InputError& e) {
    r.status = Status::Failed;
    r.error = e.what();
    r.context.reset();
  } catch (const planner::Cancelled&) {
    r.status = Status::Cancelled;
    r.error = "cancelled";
  }
  if (r.context) r.context->set_executor(idle_executor());
}

}  // namespace

PlanResult run_plan(const fs::path& assembly_dir, const PlanOptions& options, planner::Executor& executor,
                    const planner::CancelToken& cancel, planner::ProgressSink& progress) {
  PlanResult r;
  r.seed = options.seed;
  r.assembly_dir = assembly_dir;
  r.workcell = options.workcell;
  guarded(r, [&] {
    const std::vector<const Stage*> plan = stages_until(options.until);
    // The workcell is read first: an unknown name should not cost a full mesh load. Later stages use it.
    auto workcell = std::make_shared<const planner::Workcell>(planner::load_workcell(options.workcell));
    r.workcell = workcell->name;
    progress.progress(kLoad, 0.0, "reading meshes");
    const auto t0 = std::chrono::steady_clock::now();
    auto assembly =
        std::make_shared<const planner::Assembly>(planner::load_assembly(assembly_dir, options.load, executor, cancel));
    r.stages.push_back({kLoad, seconds_since(t0), false, {}, nullptr, {}});
    r.warnings = assembly->warnings;
    progress.progress(kLoad, 1.0, std::to_string(assembly->parts.size()) + " parts");
    run_stages(r, std::move(assembly), std::move(workcell), plan, options, executor, cancel, progress);
  });
  return r;
}

PlanResult run_plan(std::shared_ptr<const planner::Assembly> assembly, const PlanOptions& options,
                    planner::Executor& executor, const planner::CancelToken& cancel, planner::ProgressSink& progress) {
  PlanResult r;
  r.seed = options.seed;
  r.assembly_dir = assembly->dir;
  r.workcell = options.workcell;
  guarded(r, [&] {
    const std::vector<const Stage*> plan = stages_until(options.until);
    auto workcell = std::make_shared<const planner::Workcell>(planner::load_workcell(options.workcell));
    r.workcell = workcell->name;
    r.warnings = assembly->warnings;
    run_stages(r, std::move(assembly), std::move(workcell), plan, options, executor, cancel, progress);
  });
  return r;
}

// ---------------------------------------------------------------------------------------------------------------
// report.json and artifacts

namespace {

void write_atomically(const fs::path& file, const std::string& text) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) throw InputError(file.parent_path().string() + ": cannot create the folder (" + ec.message() + ")");
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw InputError(file.string() + ": cannot write the file");
  }
  fs::rename(tmp, file);
}

}  // namespace

nlohmann::json report_json(const PlanResult& r) {
  nlohmann::json j;
  j["format"] = "tandem.report/1";
  j["status"] = to_string(r.status);
  if (!r.error.empty()) j["error"] = r.error;
  j["seed"] = r.seed;
  j["versions"] = {{"tandem", TANDEM_VERSION},
                   {"assimp", std::to_string(aiGetVersionMajor()) + "." + std::to_string(aiGetVersionMinor()) + "." +
                                  std::to_string(aiGetVersionPatch())}};
  j["input"] = {{"assembly_dir", r.assembly_dir.string()}, {"workcell", r.workcell}};
  j["stages"] = nlohmann::json::array();
  for (const StageRun& s : r.stages) {
    nlohmann::json stage = {{"name", s.name}, {"seconds", s.seconds}};
    if (s.resumed) stage["resumed"] = true;
    if (s.document.is_object() && s.document.contains("counters")) stage["counters"] = s.document["counters"];
    j["stages"].push_back(stage);
    for (const auto& [key, value] : s.summary.report.items()) j[key] = value;
  }
  j["parts"] = nlohmann::json::array();
  j["contacts"] = nlohmann::json::array();
  if (const planner::Assembly* a = r.assembly()) {
    j["input"]["unit"] = planner::unit_name(a->unit);
    j["input"]["unit_source"] = a->unit_source;
    j["input"]["contact_eps_m"] = a->contact_eps_m;
    if (a->base_part) j["input"]["base_part"] = *a->base_part;
    // Present only for repaired or STEP input, so other reports stay as they were.
    if (a->repair) j["input"]["repair"] = true;
    if (!a->stage_options.empty()) j["input"]["stage_options"] = a->stage_options;
    if (a->step)
      j["input"]["step"] = {{"linear_deflection_m", a->step->linear_deflection_m},
                            {"angular_deflection_rad", a->step->angular_deflection_rad}};
    for (const auto& p : a->parts) {
      j["parts"].push_back({{"id", p.id},
                            {"file", p.file.filename().string()},
                            {"vertices", p.mesh.vertices.size()},
                            {"triangles", p.mesh.faces.size()},
                            {"volume_m3", p.stats.volume},
                            {"area_m2", p.stats.area},
                            {"surface_centroid", planner::codec::point(p.stats.surface_centroid)},
                            {"volume_centroid", planner::codec::point(p.stats.volume_centroid)},
                            {"bbox_min", planner::codec::point(p.stats.aabb.min)},
                            {"bbox_max", planner::codec::point(p.stats.aabb.max)}});
      // Where in its file the part came from, and what repair changed.
      if (!p.object.empty()) j["parts"].back()["object"] = p.object;
      if (!p.file_unit.empty()) j["parts"].back()["file_unit"] = p.file_unit;
      if (p.repair) j["parts"].back()["repair"] = planner::repair_json(*p.repair);
    }
    for (const auto& c : a->contacts)
      j["contacts"].push_back({{"a", c.a}, {"b", c.b}, {"penetration_m", c.penetration_m}});
    nlohmann::json load_timings = nlohmann::json::object();
    for (const auto& [name, s] : a->timings) load_timings[name] = s;
    j["load_timings"] = load_timings;
  }
  j["warnings"] = r.warnings;
  return j;
}

void write_artifacts(const PlanResult& result, const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out.string() + ": cannot create the output folder (" + ec.message() + ")");
  for (const StageRun& s : result.stages) {
    if (s.document.is_null()) continue;
    const Stage* stage = Registry::instance().find(s.name);
    write_atomically(out / (stage ? stage->document_file() : s.name + ".json"), s.document.dump(2) + "\n");
    if (stage && result.context && result.context->has(s.name))
      for (const File& f : stage->files(result.context->result(s.name), *result.context))
        write_atomically(out / f.path, f.bytes);
  }
  write_atomically(out / "report.json", report_json(result).dump(2) + "\n");
}

std::vector<JointTrajectory> joint_trajectories(const PlanResult& result) {
  std::vector<JointTrajectory> latest;
  for (const StageRun& s : result.stages) {
    const Stage* stage = Registry::instance().find(s.name);
    if (!stage || !result.context || !result.context->has(s.name)) continue;
    auto mine = stage->trajectories(result.context->result(s.name), *result.context);
    if (!mine.empty()) latest = std::move(mine);
  }
  return latest;
}

std::vector<std::pair<std::string, Summary>> read_summaries(const fs::path& out) {
  std::vector<std::pair<std::string, Summary>> summaries;
  for (const auto& stage : Registry::instance().stages()) {
    std::ifstream in(out / stage->document_file());
    if (!in) continue;
    try {
      summaries.emplace_back(stage->name(), stage->summary(nlohmann::json::parse(in)));
    } catch (const nlohmann::json::exception& e) {
      throw InputError((out / stage->document_file()).string() + ": not a " + stage->name() + " document (" + e.what() +
                       ")");
    }
  }
  return summaries;
}

}  // namespace tandem::pipeline
