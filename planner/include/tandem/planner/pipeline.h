#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tandem/planner/assembly.h"
#include "tandem/planner/executor.h"
#include "tandem/planner/grasps.h"
#include "tandem/planner/precedence.h"
#include "tandem/planner/sequence.h"

namespace tandem::planner {

/// The pipeline stages in the order they run (DESIGN.md "Pipeline").
enum class Stage { Load, Precedence, Grasps, Sequence, Fixture, Motion, Verify };

const char* stage_name(Stage s);
/// Parses one stage name or a comma list (the last named stage is where the run stops); throws InputError.
Stage parse_stages(const std::string& list);
/// Stages this build implements, in order; a request past the last one is refused with a clear error.
const std::vector<Stage>& implemented_stages();

/// The output of a finished stage, kept so an interrupted job resumes after it instead of recomputing it.
struct StageCheckpoint {
  nlohmann::json output;  ///< the stage's artifact document (e.g. tandem.precedence/1)
  double seconds = 0.0;   ///< wall time of the run that produced it
};

/// What a plan run is asked to do.
struct PlanOptions {
  LoadOptions load;
  std::string workcell = "panda";  ///< name (panda, ur5e, xarm7) or a workcell JSON / URDF file
  std::uint64_t seed = 0;          ///< every random choice of the run derives from it
  Stage until = Stage::Load;       ///< stop after this stage
  PrecedenceOptions precedence;    ///< its seed is replaced by `seed`
  GraspOptions grasps;             ///< its seed is replaced by `seed`
  SequenceOptions sequence;        ///< its seed is replaced by `seed`
  /// Stages finished by an earlier, interrupted run of the same job: read back instead of recomputed. Loading is
  /// always redone (it is the cheap parse of the input that every later stage refers to).
  std::map<Stage, StageCheckpoint> resume;
  /// Called when a stage finishes (not for resumed ones), so a caller can store its checkpoint durably.
  std::function<void(Stage, const StageCheckpoint&)> on_stage_done;
};

/// Outcome of a run: the typed status, the loaded assembly and the per-stage wall times.
struct PlanResult {
  std::string status = "succeeded";  ///< succeeded | failed | infeasible | cancelled
  std::string error;                 ///< when not succeeded
  std::uint64_t seed = 0;
  std::filesystem::path assembly_dir;
  std::string workcell;
  std::optional<Assembly> assembly;
  std::optional<PrecedenceResult> precedence;  ///< when the precedence stage ran
  std::optional<GraspResult> grasps;           ///< when the grasp stage ran
  std::optional<SequenceResult> sequence;      ///< when the sequence stage ran
  /// The artifact document of every finished stage (what `<stage>.json` holds), keyed by stage; a resumed stage
  /// keeps its checkpointed document, so the files match an uninterrupted run byte for byte.
  std::map<Stage, nlohmann::json> documents;
  std::vector<std::pair<std::string, double>> stage_seconds;
  std::vector<std::string> resumed_stages;  ///< stages read back from a checkpoint
  std::vector<std::string> warnings;
};

/// Runs the pipeline in-process up to `options.until`. Bad input becomes status "failed" with the message in
/// `error`; it never throws for input problems.
PlanResult run_plan(const std::filesystem::path& assembly_dir, const PlanOptions& options, Executor& executor,
                    const CancelToken& cancel, ProgressSink& progress);

/// The `tandem.report/1` document of a run.
nlohmann::json report_json(const PlanResult& result);

/// Writes the artifacts of a run into `out` (report.json, and each finished stage's file); every file is written
/// to a temporary name first and renamed, so a reader never sees half a file.
void write_artifacts(const PlanResult& result, const std::filesystem::path& out);

}  // namespace tandem::planner
