#pragma once
// The pipeline (DESIGN.md "Pipeline"): load the assembly, then run the registered stages in order, checkpointing
// each; report.json and the artifact files. The daemon, the CLI, the tests and the benchmarks all run this code.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/pipeline/stage.h"

namespace tandem::pipeline {

/// The name of the loading step, which every run does first (it is not a registered stage: it has no checkpoint).
inline constexpr const char* kLoad = "load";

/// Every name `--stages` accepts, in run order: "load", then the registered stages.
std::vector<std::string> stage_names();
/// Parses a stage name or a comma list (the last named stage is where the run stops); throws InputError naming
/// the unknown or not-yet-implemented stage and listing the known ones.
std::string parse_until(const std::string& list);
/// The stages a run that stops after `until` runs, in order: `until` and everything it needs ("" = every stage).
std::vector<const Stage*> stages_until(const std::string& until);

/// The output of a finished stage, kept so an interrupted job resumes after it instead of recomputing it.
struct Checkpoint {
  nlohmann::json document;  ///< the stage's artifact document (e.g. tandem.precedence/1)
  double seconds = 0.0;     ///< wall time of the run that produced it
};

/// What a plan run is asked to do.
struct PlanOptions {
  planner::LoadOptions load;
  std::string workcell = "panda";  ///< name (panda, ur5e, xarm7) or a workcell JSON / URDF file
  std::uint64_t seed = 0;          ///< every random choice of every stage derives from it
  std::string until;               ///< stop after this stage (see stages_until); empty: run every stage
  StageOptions stages;  ///< per-stage settings (PrecedenceOptions, GraspOptions, ...); seeds come from `seed`
  /// Stages finished by an earlier, interrupted run of the same job, by stage name: read back instead of
  /// recomputed. Loading is always redone (it is the cheap parse of the input that every later stage refers to).
  std::map<std::string, Checkpoint> resume;
  /// A folder that survives a restart of the job (Context::work_dir): where a stage keeps partial work. Empty: none.
  std::filesystem::path work_dir;
  /// Called when a stage finishes (not for resumed ones), so a caller can store its checkpoint durably.
  std::function<void(const std::string& stage, const Checkpoint&)> on_stage_done;
};

/// A job's request as the CLI's flags and the DDS JobRequest carry it.
struct PlanRequest {
  std::string unit;                 ///< "", "mm", "cm" or "m" ("" = assembly.json, else cm)
  std::string unit_field = "unit";  ///< what an error calls the unit: the field the user set ("--unit" on the CLI)
  std::string workcell = "panda";
  std::uint64_t seed = 0;
  std::string stages;  ///< `--stages` ("" = every stage)
  bool repair = false;  ///< `--repair`: repair the meshes before validation (also "repair" in assembly.json)
  std::size_t max_parts = planner::LoadOptions{}.max_parts;
  std::size_t max_triangles = planner::LoadOptions{}.max_triangles;
  /// `--option STAGE.KEY=VALUE`, each as parse_stage_option reads it.
  std::vector<std::string> options;
};
/// Adds one `STAGE.KEY=VALUE` option to `into` ({stage: {key: value}}): VALUE as JSON when it parses (numbers,
/// true/false, quoted strings, arrays, objects), else as a string. Throws InputError naming the option when it is
/// not of that shape or STAGE is not a registered stage.
void parse_stage_option(const std::string& option, nlohmann::json& into);
/// The options of a request; throws InputError for a bad unit or stage list (naming the field).
PlanOptions plan_options(const PlanRequest& request);

/// One stage of a run (load included): its wall time, whether it was read back from a checkpoint, its outcome,
/// document and summary.
struct StageRun {
  std::string name;
  double seconds = 0.0;
  bool resumed = false;
  Outcome outcome;
  nlohmann::json document;  ///< null for load
  Summary summary;
};

/// Outcome of a run: the typed status, the context (the loaded assembly and every stage's typed result) and the
/// record of each stage.
struct PlanResult {
  Status status = Status::Succeeded;
  std::string error;  ///< when not succeeded: "<stage>: <message>"
  std::uint64_t seed = 0;
  std::filesystem::path assembly_dir;
  std::string workcell;
  std::shared_ptr<Context> context;  ///< null when loading failed
  std::vector<StageRun> stages;      ///< in run order, load first
  std::vector<std::string> warnings;

  const planner::Assembly* assembly() const { return context ? &context->assembly() : nullptr; }
  /// The typed result of a stage that ran, or nullptr.
  template <class T>
  const T* get(const std::string& stage) const {
    return context && context->has(stage) ? &context->get<T>(stage) : nullptr;
  }
  /// The record of a stage that ran, or nullptr.
  const StageRun* stage(const std::string& name) const;
};

/// Runs the pipeline in-process up to `options.until`. Bad input becomes status Failed with the message in
/// `error`; it never throws for input problems.
PlanResult run_plan(const std::filesystem::path& assembly_dir, const PlanOptions& options, planner::Executor& executor,
                    const planner::CancelToken& cancel, planner::ProgressSink& progress);

/// The same on an assembly already loaded (or built in memory): the stages only, no load record.
PlanResult run_plan(std::shared_ptr<const planner::Assembly> assembly, const PlanOptions& options,
                    planner::Executor& executor, const planner::CancelToken& cancel, planner::ProgressSink& progress);

/// Runs one registered stage on a context that holds the results it needs and stores its result there (what a
/// benchmark repeating one stage calls). Throws std::logic_error for an unknown stage, Cancelled when cancelled.
StageRun run_stage(const std::string& name, Context& context, const planner::CancelToken& cancel,
                   planner::ProgressSink& progress);

/// The `tandem.report/1` document of a run.
nlohmann::json report_json(const PlanResult& result);

/// The summaries of the stage documents in an artifact folder (what `tandem plan --out` wrote or `tandem fetch`
/// got), by stage name in run order; stages without a `<name>.json` there are left out.
std::vector<std::pair<std::string, Summary>> read_summaries(const std::filesystem::path& out);

/// The joint trajectories of a run, for a robot, as the last stage that ran and has any left them
/// (Stage::trajectories): after verify, the motion stage's with their verdicts; after motion, unverified; empty when
/// no such stage ran.
std::vector<JointTrajectory> joint_trajectories(const PlanResult& result);

/// Overrides of what a plan output folder's report.json names (`--assembly`, `--workcell` of `tandem view` and
/// `tandem evaluate`).
struct PlanFolderOptions {
  std::filesystem::path assembly;  ///< the assembly folder or STEP file; empty: report.json's input.assembly_dir
  std::string workcell;            ///< name or file; empty: report.json's input.workcell
};

/// What a plan in an output folder ran on, from its report.json: the assembly (input.assembly_dir as written,
/// relative to the working directory or else to the output folder's parent), the load options it recorded (unit,
/// repair, STEP tessellation), the workcell and the seed.
struct PlanInput {
  std::filesystem::path assembly_dir;
  planner::LoadOptions load;
  std::string workcell;
  std::uint64_t seed = 0;
  nlohmann::json report;  ///< report.json as read
};
/// Reads report.json of `out`; throws InputError when it is absent or malformed, or the assembly is not found.
PlanInput plan_input(const std::filesystem::path& out, const PlanFolderOptions& options = {});

/// Reads a plan output folder back into a run without recomputing anything: loads the assembly and reads each
/// stage document in run order, up to the first one absent, as that stage's checkpoint; the run stops, as a plan
/// does, at the first stage that did not succeed. Bad input gives status Failed, as run_plan.
PlanResult read_plan(const std::filesystem::path& out, const PlanFolderOptions& options, planner::Executor& executor);

/// Writes the artifacts of a run into `out` (report.json, each finished stage's `<name>.json` and files); every
/// file is written to a temporary name first and renamed, so a reader never sees half a file.
void write_artifacts(const PlanResult& result, const std::filesystem::path& out);

}  // namespace tandem::pipeline
