// Verification per shared Fabrica assembly on the Panda workcell: every arm motion of the motion stage's plan
// simulated in Simbody (computed-torque tracking under gravity, each simulated configuration checked against the
// motion scene) and each step's sub-assembly settled for stability, timed apart and as the stage runs them, beside
// the 3 s target. The upstream stages (precedence to motion) run once through the pipeline and are not timed.
// Usage: build/bin/bench_verify [--workers K] [--only ASSEMBLY] [--cache DIR] [--stability-seconds S]
//        [--contact field|mesh] [--no-scene] [--transition-velocity V] [--friction-stiffness K] [--damping-time T]
//        [--accuracy A]
//        (--cache keeps the upstream stage documents per assembly; --stability-seconds simulates each
//        sub-assembly for up to S seconds instead of 1). A stability run stops early once its parts are at rest or
//        a part has moved beyond a limit: "stability simulated s" is the simulated time summed over the steps.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "bench_common.h"
#include "tandem/fixture/fixture.h"
#include "tandem/planner/clock.h"
#include "tandem/sim/verify.h"

using namespace tandem::planner;
using namespace tandem::sim;

namespace {

// The motion scene asked with motion.json's task indices, its calls timed (summed over the worker threads).
class TimedScene : public SceneCheck {
 public:
  TimedScene(const TaskScenes& scenes, const std::vector<std::size_t>& indices) : scenes_(scenes), indices_(indices) {}
  SceneContact contact(std::size_t task, double t, const Eigen::VectorXd& q) const override {
    const auto t0 = std::chrono::steady_clock::now();
    SceneContact c = scenes_.contact(indices_[task], t, q);
    nanoseconds_ += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    return c;
  }
  double seconds() const { return static_cast<double>(nanoseconds_.load()) * 1e-9; }

 private:
  const TaskScenes& scenes_;
  const std::vector<std::size_t>& indices_;
  mutable std::atomic<long long> nanoseconds_{0};
};

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {1, 2});
  std::string only, cache;
  double stability_seconds = 1.0;
  std::string contact = "field";
  double transition = StabilityOptions().transition_velocity;
  double friction_stiffness = StabilityOptions().friction_stiffness;
  double damping_time = StabilityOptions().damping_time;
  double accuracy = StabilityOptions().accuracy;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--cache")) cache = argv[i + 1];
    if (!std::strcmp(argv[i], "--stability-seconds")) stability_seconds = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--contact")) contact = argv[i + 1];
    if (!std::strcmp(argv[i], "--transition-velocity")) transition = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--friction-stiffness")) friction_stiffness = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--damping-time")) damping_time = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--accuracy")) accuracy = std::atof(argv[i + 1]);
  }
  bool scene_check = true;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--no-scene")) scene_check = false;
  const auto root = tandem::bench::fabrica_root(argv[0]);
  if (root.empty()) return 77;
  const Workcell workcell = load_workcell("panda");
  ThreadPoolExecutor executor(workers);
  std::printf("command: %s --workers %zu%s%s --stability-seconds %g --contact %s --transition-velocity %g "
              "--friction-stiffness %g --damping-time %g --accuracy %g%s (%zu threads)\n\n",
              argv[0], workers, cache.empty() ? "" : " --cache ", cache.c_str(), stability_seconds, contact.c_str(),
              transition, friction_stiffness, damping_time, accuracy, scene_check ? "" : " --no-scene", executor.concurrency());
  std::printf(
      "| assembly | arm motions | pass | simulated s | tracking wall s (scene check in) | scene build s | scene check "
      "cpu s | configurations checked | in contact | worst tracking mrad | worst torque ratio | worst velocity ratio | "
      "steps | stable | at rest | stability simulated s | stability wall s | verification wall s (apart) | verify stage "
      "wall s | largest settle mm / deg | largest drift mm / deg |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  const char* names[] = {"beam", "car", "cooling_manifold", "gamepad", "plumbers_block"};
  std::vector<std::string> notes;
  for (const char* name : names) {
    if (!only.empty() && only != name) continue;
    CancelToken cancel;
    tandem::pipeline::PlanResult in;
    try {
      in = tandem::bench::cached_upstream(root / name, "motion", workcell.name, cache,
                                          {"precedence", "grasps", "sequence", "fixture", "motion"}, executor);
    } catch (const std::exception& e) {
      std::printf("| %s | upstream failed | | | | | | | | | | | | | | | | | | | |\n", name);
      notes.push_back(std::string(name) + ": " + std::string(e.what()).substr(0, 200));
      continue;
    }
    const Assembly& a = *in.assembly();
    std::vector<std::size_t> indices;
    const std::vector<ArmTask> tasks = arm_tasks(*in.get<MotionResult>("motion"), indices);
    auto t0 = std::chrono::steady_clock::now();
    std::optional<TaskScenes> scenes;
    std::optional<TimedScene> scene;
    if (scene_check) {
      scenes.emplace(a, workcell, tandem::fixture::pickup_scene(*in.get<tandem::fixture::FixtureResult>("fixture")),
                     *in.get<MotionResult>("motion"), MotionOptions{}, executor);
      scene.emplace(*scenes, indices);
    }
    const double scene_build = seconds_since(t0);
    Verification v;
    v.tasks = verify_tasks(tasks, workcell, a, {}, scene ? &*scene : nullptr, executor, cancel);
    const double task_wall = seconds_since(t0);
    double simulated = 0, err = 0, torque = 0, velocity = 0;
    std::size_t pass = 0, checked = 0, touching = 0;
    for (std::size_t i = 0; i < v.tasks.size(); ++i) {
      TaskReport& r = v.tasks[i];
      r.index = indices[i];
      simulated += r.duration;
      err = std::max(err, r.max_tracking_error);
      torque = std::max(torque, r.max_torque_ratio);
      velocity = std::max(velocity, r.max_velocity_ratio);
      pass += r.pass;
      checked += r.scene_checked;
      touching += r.contacts_outside_windows;
    }
    StabilityOptions so;
    so.duration = stability_seconds;
    so.transition_velocity = transition;
    so.friction_stiffness = friction_stiffness;
    so.damping_time = damping_time;
    so.accuracy = accuracy;
    so.model = contact == "mesh" ? ContactModel::Mesh : ContactModel::Field;
    t0 = std::chrono::steady_clock::now();
    v.steps = verify_stability(sequence_subassemblies(a, *in.get<SequenceResult>("sequence"), workcell),
                               workcell.table_z, so, executor, cancel);
    const double step_wall = seconds_since(t0);
    // The stage as the pipeline runs it: tracking, scene check and settling in one parallel loop.
    VerifyOptions vo;
    vo.stability = so;
    vo.check_scene = scene_check;
    NullProgress quiet;
    t0 = std::chrono::steady_clock::now();
    const VerifyResult stage =
        verify_plan(a, *in.get<SequenceResult>("sequence"), *in.get<MotionResult>("motion"), workcell,
                    tandem::fixture::pickup_scene(*in.get<tandem::fixture::FixtureResult>("fixture")), vo, executor,
                    cancel, quiet);
    const double stage_wall = seconds_since(t0);
    if (stage.verification.pass() != v.pass()) notes.push_back(std::string(name) + ": the stage's verdict differs");
    double settle = 0, settle_turn = 0, drift = 0, turn = 0, step_simulated = 0;
    std::size_t stable = 0, at_rest = 0;
    for (const StabilityReport& r : v.steps) {
      stable += r.stable;
      at_rest += r.at_rest;
      step_simulated += r.simulated;
      for (const PartStability& p : r.parts) {
        settle = std::max(settle, p.settle_distance), settle_turn = std::max(settle_turn, p.settle_rotation);
        drift = std::max(drift, p.drift_distance), turn = std::max(turn, p.drift_rotation);
      }
    }
    std::printf(
        "| %s | %zu | %zu | %.1f | %.2f | %.2f | %.2f | %zu | %zu | %.3g | %.3f | %.3f | %zu | %zu | %zu | %.2f | %.2f "
        "| %.2f | %.2f | %.3g / %.3g | %.3g / %.3g |\n",
        name, v.tasks.size(), pass, simulated, task_wall, scene_build, scene ? scene->seconds() : 0.0, checked,
        touching, err * 1e3, torque, velocity, v.steps.size(), stable, at_rest,
        step_simulated, step_wall, task_wall + step_wall, stage_wall, settle * 1e3, settle_turn * 180 / M_PI, drift * 1e3,
        turn * 180 / M_PI);
    std::fflush(stdout);
    for (const auto& f : v.failures()) notes.push_back(std::string(name) + ": " + f);
  }
  if (!notes.empty()) std::printf("\n");
  for (const auto& n : notes) std::printf("- %s\n", n.c_str());
  return 0;
}
