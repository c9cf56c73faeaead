// Reading a plan output folder back (`tandem view`, `tandem evaluate`): report.json's input, then the stage
// documents as checkpoints.
#include <fstream>

#include "tandem/pipeline/pipeline.h"
#include "tandem/planner/error.h"
#include "tandem/planner/json.h"

namespace tandem::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;
using planner::InputError;

namespace {

// The assembly folder: the option, else report.json's input.assembly_dir as written (relative to where `tandem
// plan` ran), tried against the working directory and then beside the output folder.
fs::path assembly_path(const fs::path& out, const json& report, const PlanFolderOptions& options) {
  if (!options.assembly.empty()) {
    if (!fs::exists(options.assembly)) throw InputError("--assembly " + options.assembly.string() + ": not found");
    return options.assembly;
  }
  const json& input = report.at("input");
  if (!input.contains("assembly_dir") || !input.at("assembly_dir").is_string())
    throw InputError((out / "report.json").string() + ": input.assembly_dir missing; pass --assembly DIR");
  const fs::path dir = input.at("assembly_dir").get<std::string>();
  for (const fs::path& candidate : {dir, fs::absolute(out).parent_path() / dir})
    if (fs::exists(candidate)) return candidate;
  throw InputError((out / "report.json").string() + ": the assembly folder '" + dir.string() +
                   "' it names is not there (relative to the working directory or to " +
                   fs::absolute(out).parent_path().string() + "); pass --assembly DIR");
}

// The load options the plan ran with, as far as report.json records them (unit, repair, STEP tessellation, stage
// options).
planner::LoadOptions load_options(const json& input) {
  planner::LoadOptions o;
  if (input.contains("unit")) o.unit = planner::parse_unit(input.at("unit").get<std::string>(), "report input.unit");
  o.repair = input.value("repair", false);
  if (input.contains("stage_options")) o.stage_options = input.at("stage_options");
  if (input.contains("step")) {
    o.step.linear_deflection_m = input.at("step").at("linear_deflection_m").get<double>();
    o.step.angular_deflection_rad = input.at("step").at("angular_deflection_rad").get<double>();
  }
  return o;
}

}  // namespace

PlanInput plan_input(const fs::path& out, const PlanFolderOptions& options) {
  const fs::path file = out / "report.json";
  if (!fs::is_regular_file(file))
    throw InputError(file.string() + ": not found (is " + out.string() +
                     " the --out folder of `tandem plan` or `tandem fetch`?)");
  PlanInput p;
  p.report = planner::codec::read_json_file(file);
  planner::codec::check_format(p.report, "tandem.report/1", file.string());
  planner::codec::read_document(file.string(), [&] {
    p.workcell = options.workcell.empty() ? p.report.at("input").value("workcell", std::string("panda"))
                                          : options.workcell;
    p.seed = p.report.value("seed", std::uint64_t{0});
    p.load = load_options(p.report.at("input"));
    p.assembly_dir = assembly_path(out, p.report, options);
    return 0;
  });
  return p;
}

PlanResult read_plan(const fs::path& out, const PlanFolderOptions& options, planner::Executor& executor) {
  PlanInput input;
  try {
    input = plan_input(out, options);
  } catch (const InputError& e) {
    PlanResult r;
    r.status = planner::Status::Failed;
    r.error = e.what();
    return r;
  }
  PlanOptions o;
  o.load = input.load;
  o.workcell = input.workcell;
  o.seed = input.seed;
  o.until = kLoad;
  for (const auto& stage : Registry::instance().stages()) {
    const fs::path file = out / stage->document_file();
    if (!fs::is_regular_file(file)) break;
    json doc;
    try {
      doc = planner::codec::read_json_file(file);
    } catch (const InputError& e) {
      PlanResult r;
      r.status = planner::Status::Failed;
      r.error = e.what();
      return r;
    }
    o.resume[stage->name()] = {std::move(doc), 0.0};
    o.until = stage->name();
  }
  planner::CancelToken cancel;
  planner::NullProgress quiet;
  return run_plan(input.assembly_dir, o, executor, cancel, quiet);
}

}  // namespace tandem::pipeline
