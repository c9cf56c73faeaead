// The built-in stages, in run order: one registration each. A stage library (planner, fixture, sim) exposes plain
// functions — plan_X, X_json, X_from_json, X_summary — and is adapted to the stage contract here.
#include "stages.h"

#include "tandem/fixture/fixture.h"
#include "tandem/pipeline/insertion.h"
#include "tandem/planner/error.h"
#include "tandem/planner/grasps.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/precedence.h"
#include "tandem/planner/sequence.h"
#include "tandem/sim/verify.h"

namespace tandem::pipeline {
namespace {

using nlohmann::json;
using planner::CancelToken;
using planner::ProgressSink;

/// A stage's settings with the job's seed: every random choice of a run derives from it.
template <class Options>
Options seeded(const Context& c) {
  Options o = c.options<Options>();
  o.seed = c.seed();
  return o;
}

/// The outcome of a planner result (status + message), with the document fields that explain a failure.
template <class Result>
Outcome outcome_of(const Result& r, json explanation = json::object()) {
  return {r.status, r.message, std::move(explanation)};
}

/// A planner summary document ({"text", fields...}) as a Summary; `report` names fields copied into report.json.
Summary summary_of(json s, std::initializer_list<const char*> report = {}) {
  Summary out;
  out.text = s.at("text").get<std::string>();
  s.erase("text");
  for (const char* key : report)
    if (!s.at(key).is_null()) out.report[key] = s.at(key);
  out.fields = std::move(s);
  return out;
}

// The verify stage's stability bounds a request may set (stage_options.verify), in millimetres and degrees.
struct VerifyBound {
  const char* key;
  double sim::StabilityOptions::*field;
  double to_si;
};
const VerifyBound kVerifyBounds[] = {{"settle_mm", &sim::StabilityOptions::settle_distance, 1e-3},
                                     {"settle_deg", &sim::StabilityOptions::settle_rotation, M_PI / 180},
                                     {"drift_mm", &sim::StabilityOptions::drift_distance, 1e-3},
                                     {"drift_deg", &sim::StabilityOptions::drift_rotation, M_PI / 180}};

sim::VerifyOptions requested_verify(const Context& c) {
  sim::VerifyOptions o = c.options<sim::VerifyOptions>();
  o.motion = seeded<planner::MotionOptions>(c);
  const json requested = c.request_options("verify");
  for (const VerifyBound& b : kVerifyBounds) {
    if (!requested.contains(b.key)) continue;
    const json& v = requested.at(b.key);
    if (!v.is_number() || v.get<double>() <= 0)
      throw planner::InputError(std::string("stage_options.verify.") + b.key + ": expected a number > 0, got " +
                                v.dump());
    o.stability.*b.field = v.get<double>() * b.to_si;
  }
  return o;
}

/// Rows of doubles from Eigen vectors (one per sample).
std::vector<std::vector<double>> rows(const std::vector<Eigen::VectorXd>& samples) {
  std::vector<std::vector<double>> out;
  for (const auto& v : samples) out.emplace_back(v.data(), v.data() + v.size());
  return out;
}

/// The arm motions of motion.json, unverified; gripper commands have no joint samples and are left out.
std::vector<JointTrajectory> motion_trajectories(const planner::MotionResult& r) {
  std::vector<JointTrajectory> out;
  for (std::size_t i = 0; i < r.tasks.size(); ++i) {
    const planner::MotionTask& t = r.tasks[i];
    if (t.trajectory.times.empty()) continue;
    JointTrajectory j;
    j.task = static_cast<int>(i);
    j.arm = planner::to_string(t.arm);
    j.kind = planner::to_string(t.kind);
    j.part = t.part;
    j.joint_names = t.joint_names;
    j.times = t.trajectory.times;
    j.positions = rows(t.trajectory.positions);
    j.velocities = rows(t.trajectory.velocities);
    j.accelerations = rows(t.trajectory.accelerations);
    out.push_back(std::move(j));
  }
  return out;
}

/// The motion stage's trajectories with the verdict of each (a task verification did not report stays "").
std::vector<JointTrajectory> verified_trajectories(const sim::VerifyResult& r, const planner::MotionResult& motion) {
  std::vector<JointTrajectory> out = motion_trajectories(motion);
  for (JointTrajectory& t : out)
    for (const auto& report : r.verification.tasks)
      if (report.index == static_cast<std::size_t>(t.task)) t.verdict = report.pass ? "pass" : "fail";
  return out;
}

}  // namespace

void register_builtin_stages(Registry& registry) {
  using planner::GraspResult;
  using planner::PrecedenceResult;
  using planner::SequenceResult;

  registry.add(make_stage<PrecedenceResult>(
      "precedence", {},
      {[](const Context& c, const CancelToken& stop, ProgressSink& p) {
         return planner::plan_precedence(c.assembly(), seeded<planner::PrecedenceOptions>(c), c.executor(), stop, p);
       },
       [](const PrecedenceResult& r) {
         json blocked = json::array();
         for (const auto& b : r.blocked) blocked.push_back({{"id", b.id}, {"blocker", b.blocker}});
         return outcome_of(r, {{"blocked", blocked}});
       },
       planner::precedence_json,
       [](const json& d, const Context& c) { return planner::precedence_from_json(d, c.assembly()); },
       [](const PrecedenceResult& r, const Context&) {
         return std::vector<File>{{"precedence.dot", planner::precedence_dot(r)}};
       },
       [](const json& d) { return summary_of(planner::precedence_summary(d)); }}));

  registry.add(make_stage<GraspResult>(
      "grasps", {"precedence"},
      {[](const Context& c, const CancelToken& stop, ProgressSink& p) {
         return planner::plan_grasps(c.assembly(), c.get<PrecedenceResult>("precedence"), c.workcell(),
                                     seeded<planner::GraspOptions>(c), c.executor(), stop, p);
       },
       [](const GraspResult& r) { return outcome_of(r); }, planner::grasps_json,
       [](const json& d, const Context& c) { return planner::grasps_from_json(d, c.assembly()); }, nullptr,
       [](const json& d) { return summary_of(planner::grasps_summary(d)); }}));

  registry.add(make_stage<SequenceResult>(
      "sequence", {"precedence", "grasps"},
      {[](const Context& c, const CancelToken& stop, ProgressSink& p) {
         return planner::plan_sequence(c.assembly(), c.get<PrecedenceResult>("precedence"),
                                       c.get<GraspResult>("grasps"), c.workcell(), seeded<planner::SequenceOptions>(c),
                                       c.executor(), stop, p);
       },
       [](const SequenceResult& r) {
         json blocked = json::array();
         for (const auto& b : r.blocked) blocked.push_back({{"part", b.part}, {"constraint", b.constraint}});
         return outcome_of(r, {{"remaining", r.remaining}, {"blocked", blocked}});
       },
       planner::sequence_json,
       [](const json& d, const Context& c) { return planner::sequence_from_json(d, c.assembly()); }, nullptr,
       [](const json& d) { return summary_of(planner::sequence_summary(d), {"objective"}); }}));

  using fixture::FixtureResult;
  registry.add(make_stage<FixtureResult>(
      "fixture", {"precedence", "grasps", "sequence"},
      {[](const Context& c, const CancelToken& stop, ProgressSink& p) {
         return fixture::plan_fixture(c.assembly(), c.get<PrecedenceResult>("precedence"), c.get<GraspResult>("grasps"),
                                      c.get<SequenceResult>("sequence"), c.workcell(),
                                      c.options<fixture::FixtureOptions>(), c.executor(), stop, p);
       },
       [](const FixtureResult& r) {
         return outcome_of(r, {{"part", r.failure.part}, {"other", r.failure.other}});
       },
       fixture::fixture_json,
       [](const json& d, const Context& c) {
         return fixture::fixture_from_json(d, c.assembly(), c.workcell(), c.executor());
       },
       [](const FixtureResult& r, const Context&) {
         std::vector<File> files;
         for (auto& f : fixture::fixture_files(r)) files.push_back({f.path, f.bytes});
         return files;
       },
       [](const json& d) { return summary_of(fixture::fixture_summary(d)); }}));

  using planner::MotionResult;
  registry.add(make_stage<MotionResult>(
      "motion", {"precedence", "grasps", "sequence", "fixture"},
      {[](const Context& c, const CancelToken& stop, ProgressSink& p) {
         return planner::plan_motion(c.assembly(), c.get<PrecedenceResult>("precedence"), c.get<GraspResult>("grasps"),
                                     c.get<SequenceResult>("sequence"), c.workcell(),
                                     fixture::pickup_scene(c.get<FixtureResult>("fixture")),
                                     seeded<planner::MotionOptions>(c), c.executor(), stop, p);
       },
       [](const MotionResult& r) {
         json failure;
         if (r.failure)
           failure = {{"step", r.failure->step},
                      {"arm", planner::to_string(r.failure->arm)},
                      {"kind", planner::to_string(r.failure->kind)},
                      {"reason", r.failure->reason}};
         return outcome_of(r, {{"failure", failure}});
       },
       planner::motion_json, [](const json& d, const Context& c) { return planner::motion_from_json(d, c.assembly()); },
       nullptr, [](const json& d) { return summary_of(planner::motion_summary(d)); }, "",
       [](const MotionResult& r, const Context&) { return motion_trajectories(r); }}));

  registry.add(make_stage<InsertionStageResult>(
      "insertion", {"precedence", "motion"},
      {run_insertion_stage, [](const InsertionStageResult&) { return Outcome{}; },
       [](const InsertionStageResult& r) { return r.document; },
       [](const json& d, const Context&) { return insertion_stage_from_json(d); },
       [](const InsertionStageResult& r, const Context&) { return r.files; }, insertion_stage_summary, "", nullptr,
       insertion_stage_option_keys()}));

  using sim::VerifyResult;
  registry.add(make_stage<VerifyResult>(
      "verify", {"sequence", "fixture", "motion"},
      {[](const Context& c, const CancelToken& stop, ProgressSink& p) {
         return sim::verify_plan(c.assembly(), c.get<SequenceResult>("sequence"), c.get<MotionResult>("motion"),
                                 c.workcell(), fixture::pickup_scene(c.get<FixtureResult>("fixture")),
                                 requested_verify(c), c.executor(), stop, p);
       },
       [](const VerifyResult& r) {
         return outcome_of(r, {{"failing", r.verification.failures()}});
       },
       sim::verify_json, [](const json& d, const Context&) { return sim::verify_from_json(d); }, nullptr,
       [](const json& d) { return summary_of(sim::verify_summary(d), {"verdict", "largest_settle"}); },
       "verification.json",
       [](const VerifyResult& r, const Context& c) {
         return verified_trajectories(r, c.get<MotionResult>("motion"));
       },
       {kVerifyBounds[0].key, kVerifyBounds[1].key, kVerifyBounds[2].key, kVerifyBounds[3].key}}));
}

}  // namespace tandem::pipeline
