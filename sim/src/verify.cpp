// The verify stage: motion.json's arm motions tracked in Simbody, each sequence step's sub-assembly settled.
#include "tandem/sim/verify.h"

#include <algorithm>
#include <optional>

#include "tandem/planner/error.h"
#include "tandem/planner/format.h"

namespace tandem::sim {

using nlohmann::json;

std::vector<ArmTask> arm_tasks(const planner::MotionResult& motion, std::vector<std::size_t>& indices) {
  std::vector<ArmTask> out;
  indices.clear();
  for (std::size_t i = 0; i < motion.tasks.size(); ++i) {
    const planner::MotionTask& m = motion.tasks[i];
    if (m.kind == planner::TaskKind::Gripper || m.trajectory.times.empty()) continue;
    ArmTask t;
    t.arm = m.arm;
    t.kind = planner::to_string(m.kind);
    const planner::ArmState& s = m.start[static_cast<int>(m.arm)];
    t.gripper_ratio = s.opening;
    if (s.held) t.held = HeldPart{s.held->part, s.held->in_gripper.isometry()};
    // motion.json names joints "<arm>_<URDF joint>" (both arms share one timeline); the arm model has the URDF names.
    const std::string prefix = std::string(planner::to_string(m.arm)) + "_";
    for (const std::string& n : m.joint_names)
      t.trajectory.joint_names.push_back(n.rfind(prefix, 0) == 0 ? n.substr(prefix.size()) : n);
    t.trajectory.times = m.trajectory.times;
    t.trajectory.positions = m.trajectory.positions;
    t.trajectory.velocities = m.trajectory.velocities;
    t.trajectory.accelerations = m.trajectory.accelerations;
    out.push_back(std::move(t));
    indices.push_back(i);
  }
  return out;
}

namespace {

// The motion scene asked with motion.json's task index of each verified task.
class MotionScene : public SceneCheck {
 public:
  MotionScene(const planner::TaskScenes& scenes, const std::vector<std::size_t>& indices)
      : scenes_(scenes), indices_(indices) {}
  planner::SceneContact contact(std::size_t task, double t, const Eigen::VectorXd& q) const override {
    return scenes_.contact(indices_.at(task), t, q);
  }

 private:
  const planner::TaskScenes& scenes_;
  const std::vector<std::size_t>& indices_;
};

VerifyResult with_verdict(Verification v) {
  VerifyResult r;
  r.verification = std::move(v);
  if (!r.verification.pass()) {
    r.status = planner::Status::Failed;
    r.message = "verification failed: ";
    const auto failures = r.verification.failures();
    for (std::size_t i = 0; i < failures.size(); ++i) r.message += (i ? "; " : "") + failures[i];
  }
  return r;
}

}  // namespace

VerifyResult verify_plan(const planner::Assembly& assembly, const planner::SequenceResult& sequence,
                         const planner::MotionResult& motion, const planner::Workcell& workcell,
                         const planner::PickupScene& pickup, const VerifyOptions& options, planner::Executor& executor, const planner::CancelToken& cancel,
                         planner::ProgressSink& progress) {
  if (motion.status != planner::Status::Succeeded)
    throw planner::InputError(std::string("verify: the motion stage did not succeed (") +
                              planner::to_string(motion.status) + "), there is nothing to simulate");
  std::vector<std::size_t> indices;
  const std::vector<ArmTask> tasks = arm_tasks(motion, indices);
  Verification v;
  std::optional<planner::TaskScenes> scenes;
  std::optional<MotionScene> scene;
  if (options.check_scene) {
    scenes.emplace(assembly, workcell, pickup, motion, options.motion, executor);
    scene.emplace(*scenes, indices);
  }
  const std::vector<std::vector<PlacedPart>> subassemblies =
      options.check_stability ? sequence_subassemblies(assembly, sequence, workcell)
                              : std::vector<std::vector<PlacedPart>>{};
  progress.progress("verify", 0.0,
                    "tracking " + std::to_string(tasks.size()) + " arm motions, settling " +
                        std::to_string(subassemblies.size()) + " sub-assemblies");
  // One parallel loop over both kinds of work, the (longer) settling runs first: the cores stay busy until the end
  // instead of waiting for the last task of each kind in turn.
  v.steps.resize(subassemblies.size());
  v.tasks.resize(tasks.size());
  executor.parallel_for(subassemblies.size() + tasks.size(), [&](std::size_t i) {
    if (i < subassemblies.size()) {
      v.steps[i] = simulate_stability(subassemblies[i], workcell.table_z, options.stability, cancel);
    } else {
      const std::size_t k = i - subassemblies.size();
      v.tasks[k] = verify_task(k, tasks[k], workcell, assembly, options.tracking, scene ? &*scene : nullptr, cancel);
      v.tasks[k].index = indices[k];
    }
  });
  return with_verdict(std::move(v));
}

json verify_json(const VerifyResult& r) { return verification_json(r.verification); }

VerifyResult verify_from_json(const json& document) { return with_verdict(verification_from_json(document)); }

json verify_summary(const json& doc) {
  json failing = json::array();
  double tracking = 0, torque = 0, velocity = 0;
  for (const auto& t : doc.at("tasks")) {
    if (!t.at("pass").get<bool>())
      failing.push_back("task " + std::to_string(t.at("index").get<std::size_t>()) + " (" +
                        t.at("arm").get<std::string>() + " arm, " + t.at("kind").get<std::string>() +
                        "): " + t.at("reason").get<std::string>());
    tracking = std::max(tracking, t.at("max_tracking_error_rad").get<double>());
    torque = std::max(torque, t.at("max_torque_ratio").get<double>());
    velocity = std::max(velocity, t.at("max_velocity_ratio").get<double>());
  }
  std::size_t unstable = 0;
  // The largest settle of the plan (by angle, then distance, over every free part of every step): what an engineer
  // checks first, e.g. a wheel sagging in its shaft clearance.
  json largest = nullptr;
  for (const auto& s : doc.at("steps")) {
    for (const auto& p : s.at("parts")) {
      if (p.at("fixed").get<bool>()) continue;
      const double rad = p.at("settle_rad").get<double>(), m = p.at("settle_m").get<double>();
      if (largest.is_null() || std::make_pair(rad, m) > std::make_pair(largest.at("settle_rad").get<double>(),
                                                                        largest.at("settle_m").get<double>()))
        largest = {{"step", s.at("index").get<std::size_t>() + 1}, {"part", p.at("id")}, {"settle_m", m},
                   {"settle_rad", rad}};
    }
    if (s.at("stable").get<bool>()) continue;
    ++unstable;
    failing.push_back("step " + std::to_string(s.at("index").get<std::size_t>() + 1) + ": " +
                      s.at("reason").get<std::string>());
  }
  const std::string verdict = doc.at("verdict").get<std::string>();
  std::string text = planner::format(
      "verify: %s — %zu arm motions (worst tracking %.3f mrad, torque %.0f %%, velocity %.0f %% of the limits), %zu "
      "sub-assemblies (%zu unstable)",
      verdict.c_str(), doc.at("tasks").size(), tracking * 1e3, torque * 100, velocity * 100, doc.at("steps").size(),
      unstable);
  if (!largest.is_null())
    text += planner::format("; largest settle: part '%s' at step %zu, %.2f mm and %.2f deg",
                            largest.at("part").get<std::string>().c_str(), largest.at("step").get<std::size_t>(),
                            1e3 * largest.at("settle_m").get<double>(),
                            largest.at("settle_rad").get<double>() * 180 / M_PI);
  for (const auto& f : failing) text += "\n  " + f.get<std::string>();
  return {{"text", text},
          {"verdict", verdict},
          {"tasks", doc.at("tasks").size()},
          {"failing", failing},
          {"steps", doc.at("steps").size()},
          {"unstable_steps", unstable},
          {"largest_settle", largest}};
}

}  // namespace tandem::sim
