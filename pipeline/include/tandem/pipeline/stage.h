#pragma once
// The stage contract (DESIGN.md "pipeline/"), in the spirit of OMPL's Planner::solve(ptc) and MoveIt Task
// Constructor's Stage: a stage declares its name and the stages it needs, runs on a Context under a cancellation
// token, returns a typed result with a typed Outcome, writes its checkpoint document (which is also its artifact
// `<name>.json`) with an exact round trip, lists the other files it writes and summarises itself for the CLI and for
// report.json. The stage libraries (planner, fixture, sim) know nothing of this contract: each stage is adapted in
// one registration in pipeline/src/stages.cpp, and tests or extensions add their own through Registration.
#include <any>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <typeindex>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/planner/status.h"

namespace tandem::pipeline {

using planner::Status;

/// How a stage ended: the typed status, a one-line message (empty on success) and a machine-readable explanation
/// (for instance the blocked parts of an infeasible precedence run).
struct Outcome {
  Status status = Status::Succeeded;
  std::string message;
  nlohmann::json explanation = nlohmann::json::object();
  bool succeeded() const { return status == Status::Succeeded; }
};

/// A file a stage writes besides `<name>.json`: a path relative to the output folder ('/' separated) and its bytes.
struct File {
  std::string path;
  std::string bytes;
};

/// What a finished stage tells the user, computed from its document alone (so a client that fetched the artifacts
/// shows the same): lines for the CLI (`tandem plan`, `submit --wait`), fields it adds to report.json, and the
/// machine-readable summary the daemon's result sample carries for it.
struct Summary {
  std::string text;                                  ///< printed as is; empty prints nothing
  nlohmann::json report = nlohmann::json::object();  ///< merged into report.json's top level (e.g. objective)
  nlohmann::json fields = nlohmann::json::object();  ///< JobResult.summary_json[name] (e.g. the plan's steps)
};

/// One timed joint trajectory planned for a robot to run (a motion task), shaped like ROS 2
/// trajectory_msgs/JointTrajectory: per sample its time from the trajectory's start (s) and, per joint of
/// `joint_names`, position (rad, or m for a prismatic joint), velocity and acceleration (per s, per s²; empty when
/// the stage gives none).
struct JointTrajectory {
  int task = 0;         ///< index of the task in motion.json's `tasks` array
  std::string arm;      ///< move | hold
  std::string kind;     ///< the task's kind (transit, transfer, insert, ...)
  std::string part;     ///< the part carried or grasped; empty when none
  std::string verdict;  ///< "pass" or "fail" once a verification stage simulated it; "" when none did
  std::vector<std::string> joint_names;
  std::vector<double> times;
  std::vector<std::vector<double>> positions, velocities, accelerations;  ///< [sample][joint]
};

/// Per-stage settings, one value per settings type: a stage reads its own type and gets the default when unset.
class StageOptions {
 public:
  template <class T>
  void set(T value) {
    values_[std::type_index(typeid(T))] = std::make_shared<const T>(std::move(value));
  }
  template <class T>
  const T& get() const {
    static const T defaults{};
    const auto it = values_.find(std::type_index(typeid(T)));
    return it == values_.end() ? defaults : *std::static_pointer_cast<const T>(it->second);
  }

 private:
  std::map<std::type_index, std::shared_ptr<const void>> values_;
};

/// The inputs of a plan run and the typed results of the stages that have run so far; read-only to stages.
class Context {
 public:
  Context(std::shared_ptr<const planner::Assembly> assembly, std::shared_ptr<const planner::Workcell> workcell,
          std::uint64_t seed, StageOptions options, planner::Executor& executor)
      : assembly_(std::move(assembly)),
        workcell_(std::move(workcell)),
        seed_(seed),
        options_(std::move(options)),
        executor_(&executor) {}

  const planner::Assembly& assembly() const { return *assembly_; }
  const planner::Workcell& workcell() const { return *workcell_; }
  /// The job's seed: every random choice of every stage derives from it.
  std::uint64_t seed() const { return seed_; }
  /// The settings of type T (defaults when the caller set none).
  template <class T>
  const T& options() const {
    return options_.get<T>();
  }
  /// The options the request gives stage `stage` (assembly.json "stage_options" and `--option`): an object, empty
  /// when none. The stage checks its keys and values.
  nlohmann::json request_options(const std::string& stage) const {
    return assembly_->stage_options.contains(stage) ? assembly_->stage_options.at(stage) : nlohmann::json::object();
  }
  /// A folder that survives a restart of the same job, for a stage's partial work (a training checkpoint), or empty
  /// when the run has none. A stage uses `work_dir() / name()`.
  const std::filesystem::path& work_dir() const { return work_dir_; }
  void set_work_dir(std::filesystem::path dir) { work_dir_ = std::move(dir); }
  /// The executor of the run; after run_plan returns, a serial one (the run's executor may be gone).
  planner::Executor& executor() const { return *executor_; }
  void set_executor(planner::Executor& executor) { executor_ = &executor; }

  bool has(const std::string& stage) const { return results_.count(stage) != 0; }
  /// The typed result of an earlier stage. Throws std::logic_error when it has not run or has another type (a
  /// stage that reads a result it did not declare in needs()).
  template <class T>
  const T& get(const std::string& stage) const {
    const auto it = results_.find(stage);
    if (it == results_.end())
      throw std::logic_error("pipeline: the result of stage '" + stage + "' was read before that stage ran");
    const T* value = std::any_cast<T>(&it->second);
    if (!value) throw std::logic_error("pipeline: the result of stage '" + stage + "' has another type");
    return *value;
  }
  /// The untyped result of an earlier stage (as its Stage returned it); throws std::logic_error when absent.
  const std::any& result(const std::string& stage) const;
  /// Stores a stage's result (the pipeline does this after each stage).
  void put(const std::string& stage, std::any result) { results_[stage] = std::move(result); }

 private:
  std::shared_ptr<const planner::Assembly> assembly_;
  std::shared_ptr<const planner::Workcell> workcell_;
  std::uint64_t seed_;
  StageOptions options_;
  planner::Executor* executor_;
  std::filesystem::path work_dir_;
  std::map<std::string, std::any> results_;
};

/// One stage of the pipeline. Implementations are stateless and shared between runs and threads.
class Stage {
 public:
  virtual ~Stage() = default;
  /// The name used by `--stages`, checkpoints, report.json and the artifact `<name>.json`: [a-z0-9_]+.
  virtual const std::string& name() const = 0;
  /// Stages whose results run() reads; they run first.
  virtual const std::vector<std::string>& needs() const = 0;
  /// Computes the stage's typed result. Throws planner::Cancelled when `stop` fires, planner::InputError for bad
  /// input; expected planning outcomes (infeasible, ...) are the result's outcome().
  virtual std::any run(const Context& context, const planner::CancelToken& stop,
                       planner::ProgressSink& progress) const = 0;
  virtual Outcome outcome(const std::any& result) const = 0;
  /// The checkpoint document, written as the artifact document_file() ("format": "tandem.<...>/1").
  virtual nlohmann::json to_json(const std::any& result) const = 0;
  /// The artifact file of the checkpoint document: `<name>.json` unless the stage names another.
  virtual std::string document_file() const { return name() + ".json"; }
  /// Reads a checkpoint document back exactly: to_json(from_json(d)) == d, and later stages compute the same
  /// results from it as from the original. Throws planner::InputError naming what is wrong.
  virtual std::any from_json(const nlohmann::json& document, const Context& context) const = 0;
  /// Files written besides `<name>.json` (precedence.dot, fixture/*.stl, ...).
  virtual std::vector<File> files(const std::any& result, const Context& context) const = 0;
  virtual Summary summary(const nlohmann::json& document) const = 0;
  /// The joint trajectories of the run as this stage leaves them, for a robot: the motion stage's planned ones, the
  /// verify stage's the same with their verdicts (tandemd publishes the verified ones on rt/tandem/trajectory); none
  /// for a stage that neither plans nor checks motion. `context` holds the results of the stages it needs.
  virtual std::vector<JointTrajectory> trajectories(const std::any& result, const Context& context) const = 0;
  /// The keys a request may give this stage in stage_options (Context::request_options); a run refuses any other
  /// before planning. The stage checks the values.
  virtual const std::vector<std::string>& option_keys() const = 0;
};

/// The typed functions of a stage with result type T; `files` and `summary` may be left empty, `trajectories` out.
template <class T>
struct StageFunctions {
  std::function<T(const Context&, const planner::CancelToken&, planner::ProgressSink&)> run;
  std::function<Outcome(const T&)> outcome;
  std::function<nlohmann::json(const T&)> to_json;
  std::function<T(const nlohmann::json&, const Context&)> from_json;
  std::function<std::vector<File>(const T&, const Context&)> files;
  std::function<Summary(const nlohmann::json&)> summary;
  std::string document = "";  ///< the checkpoint's artifact file; empty: `<name>.json`
  std::function<std::vector<JointTrajectory>(const T&, const Context&)> trajectories = nullptr;  ///< may be left out
  std::vector<std::string> options = {};  ///< the stage_options keys it reads (Stage::option_keys)
};

/// A Stage from typed functions: what one registration line in stages.cpp (or a test) builds.
template <class T>
std::shared_ptr<const Stage> make_stage(std::string name, std::vector<std::string> needs, StageFunctions<T> f) {
  class Typed final : public Stage {
   public:
    Typed(std::string n, std::vector<std::string> d, StageFunctions<T> fn)
        : name_(std::move(n)), needs_(std::move(d)), f_(std::move(fn)) {}
    const std::string& name() const override { return name_; }
    const std::vector<std::string>& needs() const override { return needs_; }
    std::any run(const Context& c, const planner::CancelToken& stop, planner::ProgressSink& p) const override {
      return f_.run(c, stop, p);
    }
    Outcome outcome(const std::any& r) const override { return f_.outcome(std::any_cast<const T&>(r)); }
    nlohmann::json to_json(const std::any& r) const override { return f_.to_json(std::any_cast<const T&>(r)); }
    std::any from_json(const nlohmann::json& d, const Context& c) const override { return f_.from_json(d, c); }
    std::vector<File> files(const std::any& r, const Context& c) const override {
      return f_.files ? f_.files(std::any_cast<const T&>(r), c) : std::vector<File>{};
    }
    Summary summary(const nlohmann::json& d) const override { return f_.summary ? f_.summary(d) : Summary{}; }
    std::string document_file() const override { return f_.document.empty() ? name_ + ".json" : f_.document; }
    std::vector<JointTrajectory> trajectories(const std::any& r, const Context& c) const override {
      return f_.trajectories ? f_.trajectories(std::any_cast<const T&>(r), c) : std::vector<JointTrajectory>{};
    }
    const std::vector<std::string>& option_keys() const override { return f_.options; }

   private:
    std::string name_;
    std::vector<std::string> needs_;
    StageFunctions<T> f_;
  };
  return std::make_shared<const Typed>(std::move(name), std::move(needs), std::move(f));
}

/// The ordered list of stages: the built-in ones (pipeline/src/stages.cpp), then any registered by an extension.
/// A stage runs after every stage it needs.
class Registry {
 public:
  /// The process-wide list, built-in stages first.
  static Registry& instance();
  /// Appends a stage. Throws std::logic_error when the name is taken or malformed, or a need is not registered.
  void add(std::shared_ptr<const Stage> stage);
  const std::vector<std::shared_ptr<const Stage>>& stages() const { return stages_; }
  /// The stage of that name, or nullptr.
  const Stage* find(const std::string& name) const;

 private:
  Registry() = default;
  std::vector<std::shared_ptr<const Stage>> stages_;
};

/// Registers a stage when its translation unit is initialised: `static Registration mock{make_stage<...>(...)};`
/// in a test or an extension linked into tandem or tandemd adds it without editing pipeline, daemon or CLI code.
struct Registration {
  explicit Registration(std::shared_ptr<const Stage> stage) { Registry::instance().add(std::move(stage)); }
};

}  // namespace tandem::pipeline
