// Reads a plan output folder for `tandem view`: report.json (required), the stage documents that are there, the
// assembly's meshes (report.json names the folder) and the workcell.
#include <fstream>
#include <sstream>

#include "tandem/planner/error.h"
#include "tandem/planner/executor.h"
#include "tandem/planner/json.h"
#include "tandem/pipeline/pipeline.h"
#include "tandem/sim/verification.h"
#include "view_model.h"

namespace tandem::client::view {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using planner::InputError;

// The document at out/name, or null when the file is not there.
json read_document(const fs::path& out, const std::string& name, const std::string& format) {
  const fs::path file = out / name;
  if (!fs::is_regular_file(file)) return nullptr;
  json doc = planner::codec::read_json_file(file);
  planner::codec::check_format(doc, format, file.string());
  return doc;
}

void read_documents(PlanFolder& f) {
  f.precedence = read_document(f.out, "precedence.json", "tandem.precedence/1");
  f.grasps = read_document(f.out, "grasps.json", "tandem.grasps/1");
  f.sequence = read_document(f.out, "sequence.json", "tandem.sequence/1");
  // The fixture stage's document is written twice: fixture/pickup.json for people and fixture.json (its checkpoint).
  f.pickup = read_document(f.out, "fixture/pickup.json", "tandem.fixture/1");
  if (f.pickup.is_null()) f.pickup = read_document(f.out, "fixture.json", "tandem.fixture/1");
  f.motion = read_document(f.out, "motion.json", "tandem.motion/1");
  f.verification = read_document(f.out, "verification.json", tandem::sim::kVerificationFormat);
  if (fs::exists(f.out / "fixture" / "fixture.stl")) f.fixture_stl = f.out / "fixture" / "fixture.stl";
}

// Typed results of the documents the animation reads poses from, when their stage succeeded.
void read_results(PlanFolder& f) {
  const auto succeeded = [](const json& doc) { return doc.is_object() && doc.value("status", "") == "succeeded"; };
  if (succeeded(f.precedence)) f.precedence_result = planner::precedence_from_json(f.precedence, *f.assembly);
  if (succeeded(f.grasps)) f.grasp_result = planner::grasps_from_json(f.grasps, *f.assembly);
}

void add_notes(PlanFolder& f) {
  const auto absent = [&](const json& doc, const char* what) {
    if (doc.is_null()) f.notes.push_back(std::string(what) + " is absent");
  };
  absent(f.precedence, "precedence.json");
  absent(f.grasps, "grasps.json");
  absent(f.sequence, "sequence.json");
  absent(f.pickup, "fixture/pickup.json");
  if (!f.fixture_stl) f.notes.push_back("fixture/fixture.stl is absent: no fixture drawn");
  const std::string instead = f.grasp_result ? "the arms are shown at the grasp stage's IK solutions along each "
                                               "part's path, jumping between steps"
                                             : "the arms stay at rest";
  if (f.motion.is_null())
    f.notes.push_back("motion.json is absent: " + instead);
  else if (f.motion.value("tasks", nlohmann::json::array()).empty())
    f.notes.push_back("motion.json has no tasks (motion " + f.motion.value("status", std::string("?")) +
                      "): " + instead);
  absent(f.verification, "verification.json");
}

}  // namespace

PlanFolder read_plan_folder(const fs::path& out, const ViewOptions& options) {
  PlanFolder f;
  f.out = out;
  const pipeline::PlanInput input = pipeline::plan_input(out, {options.assembly, options.workcell});
  f.report = input.report;
  f.workcell = planner::load_workcell(input.workcell);
  planner::ThreadPoolExecutor executor(1);
  planner::CancelToken cancel;
  f.assembly = std::make_shared<const planner::Assembly>(
      planner::load_assembly(input.assembly_dir, input.load, executor, cancel));
  read_documents(f);
  read_results(f);
  add_notes(f);
  return f;
}

}  // namespace tandem::client::view
