// The batched insertion environment, its evaluation and insertion.json (docs/insertion.md).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numeric>

#include "tandem/planner/error.h"
#include "tandem/planner/format.h"
#include "tandem/planner/geometry/solid.h"
#include "tandem/planner/random.h"
#include "tandem/sim/insertion.h"

namespace tandem::sim {

using planner::InputError;

namespace {

// Side faces for the clearance report: the socket's normal within 30° of perpendicular to the insertion.
constexpr double kSideCos = 0.5;
constexpr double kClearanceReach = 2e-3;
// Environments stepped per executor task: one environment is tens of microseconds of work.
constexpr std::size_t kChunk = 8;

double median(std::vector<double> v) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Rotation vector (axis · angle, rad) of a rotation matrix.
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Scene

InsertionScene::InsertionScene(const planner::Assembly& assembly, const planner::Workcell& workcell,
                               std::vector<InsertionTask> tasks, const InsertionSettings& settings,
                               planner::Executor& executor)
    : InsertionScene({{assembly.dir.filename().string(), &assembly, &workcell, std::move(tasks)}}, settings,
                     executor) {}

InsertionScene::InsertionScene(const std::vector<InsertionSource>& sources, const InsertionSettings& settings,
                               planner::Executor& executor)
    : settings_(settings) {
  if (settings_.substeps < 1 || !(settings_.action_period > 0) || settings_.episode_steps < 1)
    throw InputError("insertion: need substeps ≥ 1, a positive action period and episode steps ≥ 1");
  settings_.contact.dt = settings_.action_period / settings_.substeps;
  // Per source, its socket parts' fields (part ids are "source/part" across sources).
  std::vector<std::unique_ptr<planner::SolidQuery>> solids;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    const InsertionSource& src = sources[k];
    if (!src.assembly || !src.workcell) throw InputError("insertion: source '" + src.name + "' has no assembly or workcell");
    source_names_.push_back(src.name);
    std::vector<std::string> ids;
    for (const auto& t : src.tasks)
      for (const auto& s : t.socket)
        if (std::find(ids.begin(), ids.end(), s) == ids.end()) ids.push_back(s);
    std::sort(ids.begin(), ids.end());
    for (const auto& id : ids) {
      const planner::Part* part = src.assembly->find(id);
      if (!part) throw InputError("insertion: socket part '" + id + "' is not in " + src.name);
      part_ids_.push_back(src.name + "/" + id);
      fields_.push_back(std::make_unique<SignedDistanceField>(part->mesh, settings_.sdf, executor));
      solids.push_back(std::make_unique<planner::SolidQuery>(part->mesh));
    }
    tasks_.insert(tasks_.end(), src.tasks.begin(), src.tasks.end());
    task_source_.insert(task_source_.end(), src.tasks.size(), k);
  }
  if (tasks_.empty()) throw InputError("insertion: no tasks");
  bodies_.resize(tasks_.size());
  shapes_.resize(tasks_.size());
  clearances_.assign(tasks_.size(), -1.0);
  executor.parallel_for(tasks_.size(), [&](std::size_t k) {
    const InsertionTask& t = tasks_[k];
    const InsertionSource& src = sources[task_source_[k]];
    const planner::Part* plug = src.assembly->find(t.plug);
    if (!plug) throw InputError("insertion: plug '" + t.plug + "' is not in " + src.name);
    const planner::Gripper& gripper = src.workcell->move().gripper;
    // Body frame: the plug's axes with the origin at the fingertip centre; the plug, hand and fingers are one body
    // (the reference welds the plug to the hand and fixes the fingers, finger_opening more open than the grasp).
    const Eigen::Isometry3d plug_to_body(Eigen::Translation3d(-t.fingertip));
    std::vector<Eigen::Vector3d> points = sample_surface(plug->mesh, settings_.plug_sampling, plug_to_body);
    SurfaceSampling hand = settings_.plug_sampling;
    hand.spacing = hand.edge_spacing = settings_.hand_spacing;
    const double ratio = std::min(t.opening + settings_.finger_opening, gripper.max_ratio());
    for (const planner::GripperPiece& piece : gripper.geometry(ratio)) {
      const bool finger = piece.kind == planner::PieceKind::Finger;
      const auto p = sample_surface(piece.mesh, finger ? settings_.plug_sampling : hand, plug_to_body * t.gripper_in_plug);
      points.insert(points.end(), p.begin(), p.end());
    }
    bodies_[k] = make_body(cluster_points(std::move(points)), t.inertia);
    for (const auto& s : t.socket) {
      const std::string id = src.name + "/" + s;
      const int tag = static_cast<int>(std::find(part_ids_.begin(), part_ids_.end(), id) - part_ids_.begin());
      shapes_[k].push_back({fields_[static_cast<std::size_t>(tag)].get(), t.socket_pose, tag});
    }
    // Clearance at the assembled pose: exact distances (CGAL) from the plug's side points to each socket part.
    const Eigen::Vector3d dir = (t.frame.goal - t.frame.start).normalized();
    std::vector<double> gaps;
    for (const auto& p : sample_surface(plug->mesh, settings_.plug_sampling)) {
      const Eigen::Vector3d local = t.socket_pose.inverse() * (t.plug_goal * p);
      double best = kClearanceReach;
      for (const StaticShape& shape : shapes_[k]) {
        if (shape.field->lower_bound(local) > kClearanceReach) continue;
        const SdfSample q = shape.field->query(local);
        if (std::abs((t.socket_pose.linear() * q.normal).dot(dir)) > kSideCos) continue;
        best = std::min(best, solids[static_cast<std::size_t>(shape.tag)]->distance(local));
      }
      if (best < kClearanceReach) gaps.push_back(best);
    }
    clearances_[k] = median(std::move(gaps));
  });
}

std::size_t InsertionScene::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto& f : fields_) bytes += f->memory_bytes();
  for (const auto& b : bodies_)
    bytes += b.surface.points.size() * sizeof(Eigen::Vector3d) +
             b.surface.clusters.size() * sizeof(SurfacePoints::Cluster);
  return bytes;
}

// ---------------------------------------------------------------------------------------------------------------
// Environment

struct InsertionEnv::Impl {
  struct Env {
    std::size_t task = 0;
    std::uint64_t episode = 0;
    int t = 0;
    bool success = false;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // socket displacement ε, world
    BodyState body;
    Eigen::Matrix3d target_rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d target = Eigen::Vector3d::Zero();  // the last impedance target (PLAI integrates it)
    std::vector<StaticShape> shapes;  // the task's, displaced by ε
    ContactWorkspace workspace;
    std::uint64_t points_tested = 0;
  };
  std::shared_ptr<const InsertionScene> scene;
  std::uint64_t seed = 0;
  std::size_t first = 0;
  std::vector<Env> envs;
  std::vector<std::size_t> order;  // environments by task: neighbours in a chunk touch the same distance-field blocks
  InsertionBatch batch;
  std::atomic<std::uint64_t> steps{0};

  const InsertionTask& task(const Env& e) const { return scene->tasks()[e.task]; }

  Eigen::Vector3d plug_point(const Env& e) const {
    const InsertionTask& t = task(e);
    return e.body.rotation * (t.reference - t.fingertip) + e.body.position;
  }

  void start_episode(std::size_t i) {
    Env& e = envs[i];
    const InsertionTask& t = task(e);
    planner::SplitMix rng(seed ^ planner::stable_hash(std::to_string(first + i) + "/" + std::to_string(e.episode)));
    const double noise = scene->settings().socket_noise;
    for (int k = 0; k < 3; ++k) e.offset[k] = (2 * rng.uniform() - 1) * noise;
    e.body = BodyState{};
    e.body.rotation = t.plug_start.linear();
    e.body.position = t.plug_start * t.fingertip;
    e.target_rotation = e.body.rotation;
    e.target = e.body.position;
    e.shapes = scene->shapes(e.task);
    for (StaticShape& s : e.shapes) s.pose.pretranslate(e.offset);
    e.workspace.reset();
    e.t = 0;
    e.success = false;
  }

  // Observation and critic state of environment i into the batch.
  void observe(std::size_t i) {
    const Env& e = envs[i];
    const PathFrame& f = task(e).frame;
    const Eigen::Vector3d p = plug_point(e);
    const Eigen::Vector3d o = f.to_frame(f.goal - p), real = f.to_frame(f.goal + e.offset - p);
    for (int k = 0; k < 3; ++k) {
      batch.observation[3 * i + k] = static_cast<float>(o[k]);
      batch.state[6 * i + k] = static_cast<float>(o[k]);
      batch.state[6 * i + 3 + k] = static_cast<float>(real[k]);
    }
  }

  void step_env(std::size_t i, const float* actions) {
    Env& e = envs[i];
    const InsertionTask& t = task(e);
    const InsertionSettings& s = scene->settings();
    const RigidBody& body = scene->body(e.task);
    // The wrench of the reference's task-space impedance, from the state at the start of the action and held for
    // its substeps: target = measured fingertip + Δ, orientation held at the reset's.
    const Eigen::Vector3d a =
        actions ? Eigen::Vector3d(actions[3 * i], actions[3 * i + 1], actions[3 * i + 2]) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d delta = t.frame.target_delta(a, plug_point(e), s.action_scale, actions == nullptr);
    e.target = next_target(s.target, t.frame, e.target, e.body.position, delta);
    Vector6d spring, damper;
    spring << s.stiffness * (s.target.plai ? Eigen::Vector3d(e.target - e.body.position) : delta),
        s.rot_stiffness * rotation_vector(e.target_rotation * e.body.rotation.transpose());
    auto damping = [&] {
      damper << -s.damping * e.body.velocity, -s.rot_damping * e.body.angular_velocity;
    };
    damping();
    for (int k = 0; k < s.substeps; ++k) {
      if (s.damping_every_substep) damping();
      step_body(body, e.body, spring + damper, e.shapes, s.contact, e.workspace);
      e.points_tested += e.workspace.points_tested();
    }
    const Eigen::Vector3d p = plug_point(e);
    const double error = t.frame.to_frame(p - (t.frame.goal + e.offset)).norm();
    batch.reward[i] = static_cast<float>(-s.reward_scale * std::min(error, s.reward_cap));
    e.success = e.success || error < s.success_radius;
    ++e.t;
    batch.done[i] = 0;
    if (e.t >= s.episode_steps) {
      observe(i);
      std::copy_n(&batch.state[6 * i], 6, &batch.final_state[6 * i]);
      batch.done[i] = 1;
      batch.success[i] = e.success ? 1 : 0;
      batch.final_error[i] = static_cast<float>((p - (t.frame.goal + e.offset)).norm());
      ++e.episode;
      start_episode(i);
    }
    observe(i);
  }

  void for_chunks(planner::Executor& executor, const std::function<void(std::size_t)>& body) {
    const std::size_t n = envs.size();
    executor.parallel_for((n + kChunk - 1) / kChunk, [&](std::size_t c) {
      for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) body(order[i]);
    });
  }
};

InsertionEnv::InsertionEnv(std::shared_ptr<const InsertionScene> scene, std::size_t count, std::uint64_t seed,
                           std::size_t first)
    : impl_(std::make_unique<Impl>()) {
  if (!scene) throw InputError("insertion environment: no scene");
  if (count == 0) throw InputError("insertion environment: no environments");
  impl_->scene = std::move(scene);
  impl_->seed = seed;
  impl_->first = first;
  impl_->envs.resize(count);
  const std::size_t tasks = impl_->scene->tasks().size();
  for (std::size_t i = 0; i < count; ++i) impl_->envs[i].task = (first + i) % tasks;
  impl_->order.resize(count);
  std::iota(impl_->order.begin(), impl_->order.end(), 0);
  std::stable_sort(impl_->order.begin(), impl_->order.end(),
                   [&](std::size_t a, std::size_t b) { return impl_->envs[a].task < impl_->envs[b].task; });
  impl_->batch.assign(count);
}

InsertionEnv::~InsertionEnv() = default;

std::size_t InsertionEnv::size() const { return impl_->envs.size(); }
std::size_t InsertionEnv::task_of(std::size_t env) const { return impl_->envs.at(env).task; }

const InsertionBatch& InsertionEnv::reset(planner::Executor& executor) { return restart(0, executor); }

std::uint64_t InsertionEnv::episode() const { return impl_->envs.front().episode; }
const InsertionBatch& InsertionEnv::batch() const { return impl_->batch; }

const InsertionBatch& InsertionEnv::restart(std::uint64_t episode, planner::Executor& executor) {
  impl_->for_chunks(executor, [&](std::size_t i) {
    impl_->envs[i].episode = episode;
    impl_->start_episode(i);
    impl_->observe(i);
    impl_->batch.done[i] = 0;
    impl_->batch.reward[i] = 0.0f;
  });
  return impl_->batch;
}

namespace {

template <class Matrix>
std::vector<double> flat(const Matrix& m) {
  return std::vector<double>(m.data(), m.data() + m.size());
}

template <class Matrix>
void unflat(const nlohmann::json& j, Matrix& m) {
  const auto v = j.get<std::vector<double>>();
  if (v.size() != static_cast<std::size_t>(m.size())) throw nlohmann::json::other_error::create(501, "size", &j);
  std::copy(v.begin(), v.end(), m.data());
}

}  // namespace

nlohmann::json InsertionEnv::state() const {
  const InsertionBatch& b = impl_->batch;
  nlohmann::json batch = {{"observation", b.observation}, {"state", b.state},   {"reward", b.reward},
                          {"done", b.done},               {"final_state", b.final_state},
                          {"success", b.success},         {"final_error", b.final_error}};
  // At an episode start every environment is what start_episode makes of its episode number: the counters and the
  // batch say it all, so a checkpoint taken there is kilobytes instead of the contact caches' tens of megabytes.
  const bool at_start = std::all_of(impl_->envs.begin(), impl_->envs.end(), [](const Impl::Env& e) { return e.t == 0; });
  if (at_start) {
    std::vector<std::uint64_t> points;
    for (const Impl::Env& e : impl_->envs) points.push_back(e.points_tested);
    return {{"episode_start", impl_->envs.front().episode}, {"count", impl_->envs.size()},
            {"points_tested", points}, {"steps", impl_->steps.load()}, {"batch", batch}};
  }
  nlohmann::json envs = nlohmann::json::array();
  for (const Impl::Env& e : impl_->envs)
    envs.push_back({{"task", e.task}, {"episode", e.episode}, {"t", e.t}, {"success", e.success},
                    {"offset", flat(e.offset)}, {"rotation", flat(e.body.rotation)},
                    {"position", flat(e.body.position)}, {"velocity", flat(e.body.velocity)},
                    {"angular_velocity", flat(e.body.angular_velocity)},
                    {"target_rotation", flat(e.target_rotation)}, {"target", flat(e.target)},
                    {"points_tested", e.points_tested}, {"workspace", e.workspace.to_json()}});
  return {{"envs", envs}, {"steps", impl_->steps.load()}, {"batch", batch}};
}

const InsertionBatch& InsertionEnv::restore(const nlohmann::json& state) {
  Impl& m = *impl_;
  try {
    if (state.contains("episode_start")) {
      const std::size_t count = state.at("count").get<std::size_t>();
      const auto points = state.at("points_tested").get<std::vector<std::uint64_t>>();
      if (count != m.envs.size() || points.size() != m.envs.size())
        throw InputError("insertion environment state: " + std::to_string(count) + " environments, expected " +
                         std::to_string(m.envs.size()));
      const std::uint64_t episode = state.at("episode_start").get<std::uint64_t>();
      for (std::size_t i = 0; i < m.envs.size(); ++i) {
        m.envs[i].episode = episode;
        m.start_episode(i);
        m.envs[i].points_tested = points[i];
      }
    } else {
      restore_envs(state.at("envs"));
    }
    m.steps = state.at("steps").get<std::uint64_t>();
    const nlohmann::json& b = state.at("batch");
    m.batch.observation = b.at("observation").get<std::vector<float>>();
    m.batch.state = b.at("state").get<std::vector<float>>();
    m.batch.reward = b.at("reward").get<std::vector<float>>();
    m.batch.done = b.at("done").get<std::vector<std::uint8_t>>();
    m.batch.final_state = b.at("final_state").get<std::vector<float>>();
    m.batch.success = b.at("success").get<std::vector<std::uint8_t>>();
    m.batch.final_error = b.at("final_error").get<std::vector<float>>();
    if (m.batch.observation.size() != 3 * m.envs.size() || m.batch.state.size() != 6 * m.envs.size())
      throw InputError("insertion environment state: the batch is not of " + std::to_string(m.envs.size()) +
                       " environments");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("insertion environment state: ") + e.what());
  }
  return m.batch;
}

void InsertionEnv::restore_envs(const nlohmann::json& envs) {
  Impl& m = *impl_;
  {
    if (envs.size() != m.envs.size())
      throw InputError("insertion environment state: " + std::to_string(envs.size()) + " environments, expected " +
                       std::to_string(m.envs.size()));
    for (std::size_t i = 0; i < m.envs.size(); ++i) {
      Impl::Env& e = m.envs[i];
      const nlohmann::json& j = envs[i];
      if (j.at("task").get<std::size_t>() != e.task)
        throw InputError("insertion environment state: environment " + std::to_string(i) + " runs another task");
      e.episode = j.at("episode").get<std::uint64_t>();
      e.t = j.at("t").get<int>();
      e.success = j.at("success").get<bool>();
      unflat(j.at("offset"), e.offset);
      unflat(j.at("rotation"), e.body.rotation);
      unflat(j.at("position"), e.body.position);
      unflat(j.at("velocity"), e.body.velocity);
      unflat(j.at("angular_velocity"), e.body.angular_velocity);
      unflat(j.at("target_rotation"), e.target_rotation);
      unflat(j.at("target"), e.target);
      e.points_tested = j.at("points_tested").get<std::uint64_t>();
      e.shapes = m.scene->shapes(e.task);
      for (StaticShape& s : e.shapes) s.pose.pretranslate(e.offset);
      e.workspace.from_json(j.at("workspace"));
    }
  }
}

const InsertionBatch& InsertionEnv::step(const float* actions, planner::Executor& executor) {
  impl_->for_chunks(executor, [&](std::size_t i) { impl_->step_env(i, actions); });
  impl_->steps.fetch_add(impl_->envs.size(), std::memory_order_relaxed);
  return impl_->batch;
}

std::uint64_t InsertionEnv::env_steps() const { return impl_->steps.load(std::memory_order_relaxed); }

std::uint64_t InsertionEnv::points_tested() const {
  std::uint64_t n = 0;
  for (const auto& e : impl_->envs) n += e.points_tested;
  return n;
}

Eigen::Isometry3d InsertionEnv::plug_pose(std::size_t env) const {
  const Impl::Env& e = impl_->envs.at(env);
  const InsertionTask& t = impl_->task(e);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = e.body.rotation;
  pose.translation() = e.body.position - e.body.rotation * t.fingertip;
  return pose;
}

Eigen::Vector3d InsertionEnv::socket_offset(std::size_t env) const { return impl_->envs.at(env).offset; }

const std::vector<Contact>& InsertionEnv::contacts(std::size_t env) const {
  return impl_->envs.at(env).workspace.contacts();
}

// ---------------------------------------------------------------------------------------------------------------
// Evaluation

std::pair<double, double> wilson_interval(std::size_t successes, std::size_t trials) {
  if (trials == 0) return {0.0, 1.0};
  const double z = 1.959963984540054, n = static_cast<double>(trials), p = successes / n;
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

InsertionEvaluation evaluate_insertion(std::shared_ptr<const InsertionScene> scene, InsertionPolicy& policy,
                                       std::size_t trials, std::uint64_t seed, planner::Executor& executor,
                                       const planner::CancelToken& cancel, planner::ProgressSink& progress,
                                       std::size_t batch) {
  if (trials == 0) throw InputError("insertion evaluation: --trials must be at least 1");
  const auto t0 = std::chrono::steady_clock::now();
  InsertionEvaluation out;
  out.policy = policy.name();
  out.seed = seed;
  out.tasks.resize(scene->tasks().size());
  for (std::size_t k = 0; k < out.tasks.size(); ++k) out.tasks[k].task = k;
  const int steps = scene->settings().episode_steps;
  std::vector<float> actions;
  std::vector<double> error_sum(out.tasks.size(), 0.0);
  for (std::size_t first = 0; first < trials; first += batch) {
    const std::size_t n = std::min(batch, trials - first);
    InsertionEnv env(scene, n, seed, first);
    const InsertionBatch* b = &env.reset(executor);
    actions.assign(3 * n, 0.0f);
    for (int k = 0; k < steps; ++k) {
      cancel.throw_if_cancelled();
      if (!policy.open_loop()) policy.act(b->observation.data(), n, actions.data());
      b = &env.step(policy.open_loop() ? nullptr : actions.data(), executor);
      if (k % 16 == 0)
        progress.progress("insertion", (first + n * (k + 1.0) / steps) / trials,
                          planner::format("%s: %zu of %zu trials", out.policy.c_str(), first, trials));
    }
    for (std::size_t i = 0; i < n; ++i) {
      TaskEvaluation& te = out.tasks[env.task_of(i)];
      ++te.trials;
      te.successes += b->success[i];
      error_sum[env.task_of(i)] += b->final_error[i];
    }
  }
  for (std::size_t k = 0; k < out.tasks.size(); ++k) {
    TaskEvaluation& te = out.tasks[k];
    te.mean_final_error = te.trials ? error_sum[k] / te.trials : 0.0;
    out.trials += te.trials;
    out.successes += te.successes;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
// insertion.json

void add_action_noise(float* actions, std::size_t n, const Eigen::Vector3d& sigma, std::uint64_t& state) {
  planner::SplitMix rng(state);
  for (std::size_t i = 0; i < 3 * n; i += 2) {
    const auto [z0, z1] = rng.normals();
    actions[i] += static_cast<float>(sigma[static_cast<Eigen::Index>(i % 3)] * z0);
    if (i + 1 < 3 * n) actions[i + 1] += static_cast<float>(sigma[static_cast<Eigen::Index>((i + 1) % 3)] * z1);
  }
  state = rng.next();
}

void GaussianPolicy::act(const float*, std::size_t n, float* actions) {
  std::fill(actions, actions + 3 * n, 0.0f);
  add_action_noise(actions, n, Eigen::Vector3d::Constant(sigma_), state_);
}

nlohmann::json insertion_json(const InsertionScene& scene, const std::vector<InsertionEvaluation>& evaluations) {
  using nlohmann::json;
  const InsertionSettings& s = scene.settings();
  json doc;
  doc["format"] = "tandem.insertion/1";
  doc["settings"] = {{"stiffness_n_per_m", s.stiffness},
                     {"damping_n_s_per_m", s.damping},
                     {"rot_stiffness_nm_per_rad", s.rot_stiffness},
                     {"rot_damping_nm_s_per_rad", s.rot_damping},
                     {"action_period_s", s.action_period},
                     {"substeps", s.substeps},
                     {"episode_steps", s.episode_steps},
                     {"action_scale_m", s.action_scale},
                     {"socket_noise_m", s.socket_noise},
                     {"success_radius_m", s.success_radius},
                     {"path_length_m", s.path_length},
                     {"friction", s.contact.friction},
                     {"fine_cell_m", s.sdf.fine_cell},
                     {"point_spacing_m", s.plug_sampling.spacing}};
  json tasks = json::array();
  for (std::size_t k = 0; k < scene.tasks().size(); ++k) {
    const InsertionTask& t = scene.tasks()[k];
    const Eigen::Vector3d d = (t.frame.goal - t.frame.start).normalized();
    const double c = scene.clearance(k);
    tasks.push_back({{"index", k},
                     {"assembly", scene.source_of(k)},
                     {"step", t.step},
                     {"motion_task", t.motion_task},
                     {"plug", t.plug},
                     {"socket", t.socket},
                     {"socket_mode", to_string(t.mode)},
                     {"direction", {d.x(), d.y(), d.z()}},
                     {"path_length_m", (t.frame.goal - t.frame.start).norm()},
                     {"clearance_m", c < 0 ? json(nullptr) : json(c)}});
  }
  doc["tasks"] = tasks;
  json evals = json::array();
  for (const InsertionEvaluation& e : evaluations) {
    const auto ci = wilson_interval(e.successes, e.trials);
    json per = json::array();
    for (const TaskEvaluation& te : e.tasks) {
      const auto tci = wilson_interval(te.successes, te.trials);
      per.push_back({{"task", te.task},
                     {"trials", te.trials},
                     {"successes", te.successes},
                     {"rate", te.rate()},
                     {"interval", {tci.first, tci.second}},
                     {"mean_final_error_m", te.mean_final_error}});
    }
    evals.push_back({{"policy", e.policy},
                     {"seed", e.seed},
                     {"trials", e.trials},
                     {"successes", e.successes},
                     {"rate", e.rate()},
                     {"interval", {ci.first, ci.second}},
                     {"seconds", e.seconds},
                     {"tasks", per}});
  }
  doc["evaluations"] = evals;
  return doc;
}

nlohmann::json insertion_summary(const nlohmann::json& document) {
  nlohmann::json out;
  const auto& tasks = document.at("tasks");
  std::string text;
  nlohmann::json rates = nlohmann::json::object();
  auto pct = [](const nlohmann::json& v) { return 100 * v.get<double>(); };
  for (const auto& e : document.at("evaluations")) {
    const std::string policy = e.at("policy").get<std::string>();
    text += planner::format("insertion, %s: %.1f %% of %zu trials succeeded (95 %% interval %.1f-%.1f %%), %zu steps\n",
                            policy.c_str(), pct(e.at("rate")), e.at("trials").get<std::size_t>(),
                            pct(e.at("interval").at(0)), pct(e.at("interval").at(1)), tasks.size());
    text += "   step  plug        socket            clearance mm  trials  success %  95 % interval  final error mm\n";
    for (const auto& te : e.at("tasks")) {
      const auto& t = tasks.at(te.at("task").get<std::size_t>());
      std::string socket;
      for (const auto& s : t.at("socket")) socket += (socket.empty() ? "" : ",") + s.get<std::string>();
      if (socket.size() > 16) socket = planner::format("%zu parts", t.at("socket").size());
      const std::string clearance =
          t.at("clearance_m").is_null() ? "-" : planner::format("%.2f", 1000 * t.at("clearance_m").get<double>());
      text += planner::format("   %4d  %-10s  %-16s  %12s  %6zu  %9.1f  %5.1f-%5.1f    %14.2f\n",
                              t.at("step").get<int>() + 1, t.at("plug").get<std::string>().c_str(), socket.c_str(),
                              clearance.c_str(), te.at("trials").get<std::size_t>(), pct(te.at("rate")),
                              pct(te.at("interval").at(0)), pct(te.at("interval").at(1)),
                              1000 * te.at("mean_final_error_m").get<double>());
    }
    rates[policy] = e.at("rate");
  }
  if (!text.empty()) text.pop_back();
  out["text"] = text;
  out["rates"] = rates;
  return out;
}

}  // namespace tandem::sim
