#pragma once
// The insertion environment of Fabrica's learning half (paper §4, docs/insertion.md): every insertion step of a
// plan as a contact-rich task — the plug with the hand and fingers as one compliant rigid body carrying the arm's
// task-space inertia, driven by the reference's task-space impedance at 30 Hz, against the socket's distance fields
// displaced by unobserved noise — with the reference's MDP (path-centric frame, plan-guided residual actions,
// latched success, distance reward), batched over many environments, and the evaluation behind Table 3.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/motion.h"
#include "tandem/planner/precedence.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/sim/rigid_contact.h"
#include "tandem/sim/sdf.h"

namespace tandem::sim {

/// Which static parts an insertion is simulated against: every part placed at that step, or only the plug's
/// precedence predecessor (what the reference simulates, so results compare with the paper's Table 3).
enum class SocketMode { Subassembly, Predecessor };
/// "subassembly", "predecessor".
const char* to_string(SocketMode mode);
/// Parses the names of to_string; throws InputError naming `where` otherwise.
SocketMode parse_socket_mode(const std::string& name, const std::string& where);

/// How an action's displacement Δ becomes the impedance target: the measured fingertip plus Δ (the reference's
/// simulation and training), or PLAI (paper §4.3), the last target plus Δ with its lead over the fingertip clipped
/// per path-frame axis (the reference's real robot: "leaky PLAI", 10, 10 and 20 mm).
struct TargetRule {
  bool plai = false;
  Eigen::Vector3d plai_clip = Eigen::Vector3d(0.01, 0.01, 0.02);  ///< m; path-frame x, y (lateral) and z (axial)
};

/// Settings of the insertion environment: the reference's values (docs/insertion.md); SI units.
struct InsertionSettings {
  double stiffness = 1000.0;       ///< translational impedance about the fingertip centre, N/m
  double damping = 63.2;           ///< N·s/m
  double rot_stiffness = 50.0;     ///< N·m/rad
  double rot_damping = 1.41;       ///< N·m·s/rad
  double action_period = 1.0 / 30.0;  ///< the stiffness wrench is computed once per action and held, s
  /// The damping wrench is recomputed every substep instead of held with the stiffness (the reference holds both):
  /// held for 1/30 s, −D·v is unstable on the Panda's task-space inertia (its wrist roll has 0.014 kg·m², and
  /// 1.41 N·m·s/rad × 1/30 s / 0.014 kg·m² = 3.3 > 2). docs/insertion.md.
  bool damping_every_substep = true;
  int substeps = 4;                ///< contact substeps per action (1/120 s each)
  int episode_steps = 127;         ///< actions per episode (no early end)
  double action_scale = 0.005;     ///< m of target motion per unit action
  double socket_noise = 0.003;     ///< the socket is displaced by U[−n, n] per world axis, unobserved, m
  double success_radius = 0.005;   ///< success: scaled-frame distance to the displaced goal below this, m
  double reward_scale = 1000.0;    ///< reward = −scale · min(scaled distance, reward_cap)
  double reward_cap = 0.03;        ///< m
  double path_length = 0.02;       ///< every path looks this long along its axis in the path frame, m
  double plug_density = 1000.0;    ///< kg/m³, for the arm's task-space inertia (the reference's asset density)
  double armature = 0.01;          ///< added to each joint's diagonal of the mass matrix, kg·m²
  double finger_opening = 0.1;     ///< the fingers are simulated this much more open than the grasp (ratio)
  TargetRule target;               ///< the reference's: measured fingertip + Δ
  ContactSettings contact;         ///< friction μ 0.75; dt is action_period / substeps
  SurfaceSampling plug_sampling;   ///< plug and finger points (1 mm, edges 0.25 mm)
  double hand_spacing = 2e-3;      ///< hand points, m
  SdfOptions sdf;                  ///< the socket parts' distance fields
};

/// The path-centric frame of one insertion (paper §4.1, docs/insertion.md §1): T(δ) = S·R·δ, where R is the
/// smallest rotation taking the insertion direction onto −z and S = diag(1, 1, 1/s) with s = path length / 0.02 m,
/// so every path looks 2 cm long along −z. When the insertion is along +z (the one direction the reference's
/// formula leaves unrotated), R is a half turn about an axis perpendicular to z (Eigen's FromTwoVectors).
struct PathFrame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< R, world → path axes
  double scale = 1.0;                                      ///< s
  Eigen::Vector3d start = Eigen::Vector3d::Zero();         ///< p_d: the plug's point before insertion, world, m
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();          ///< p_a: its planned assembled position, world, m

  /// The frame of the path start → goal; throws InputError when they coincide.
  static PathFrame make(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, double path_length = 0.02);
  /// T(δ) for a world displacement δ.
  Eigen::Vector3d to_frame(const Eigen::Vector3d& world) const;
  /// T⁻¹ of a path-frame displacement.
  Eigen::Vector3d to_world(const Eigen::Vector3d& frame) const;
  /// The action pipeline (docs/insertion.md §1): the target displacement (world, m) of the fingertip for a policy
  /// output `action` (clamped to [−1, 1]) with the plug's point at `plug`: scale·(Rᵀ·diag(1,1,s)·a + r̂), r̂ the
  /// residual toward the planned goal normalised in the scaled frame; open loop: scale·r̂.
  Eigen::Vector3d target_delta(const Eigen::Vector3d& action, const Eigen::Vector3d& plug, double scale,
                               bool open_loop) const;
};

/// The next impedance target (world, m) for an action displacement `delta` with the fingertip measured at
/// `fingertip` and the previous target `last` (world, m), by `rule`.
Eigen::Vector3d next_target(const TargetRule& rule, const PathFrame& frame, const Eigen::Vector3d& last,
                            const Eigen::Vector3d& fingertip, const Eigen::Vector3d& delta);

/// One insertion step of a plan as the environment simulates it; world frame, metres.
struct InsertionTask {
  int step = 0;                      ///< sequence step (assembly order, 0-based)
  std::size_t motion_task = 0;       ///< index of the insert task in motion.json
  std::string plug;                  ///< the part inserted
  std::vector<std::string> socket;   ///< the static parts it is simulated against
  SocketMode mode = SocketMode::Subassembly;
  Eigen::Isometry3d socket_pose = Eigen::Isometry3d::Identity();  ///< world ← assembly frame of the socket parts
  Eigen::Isometry3d plug_start = Eigen::Isometry3d::Identity();   ///< world ← plug mesh, before insertion
  Eigen::Isometry3d plug_goal = Eigen::Isometry3d::Identity();    ///< world ← plug mesh, assembled
  Eigen::Isometry3d gripper_in_plug = Eigen::Isometry3d::Identity();  ///< the move gripper's frame, plug frame
  Eigen::Vector3d fingertip = Eigen::Vector3d::Zero();  ///< the impedance's point (grasp centre), plug frame
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();  ///< the plug's tracked point (volume centroid), plug frame
  double opening = 0.0;         ///< grasp opening ratio
  Matrix6d inertia = Matrix6d::Identity();  ///< the arm's task-space inertia Λ at the fingertip, world axes
  PathFrame frame;              ///< from the reference point's start to its goal
  double table_z = 0.0;         ///< the table half-space, world z
};

/// The insertion tasks of a plan: one per insert task of `motion`, in order. The plug carries its planned grasp; the
/// socket is every part placed at that step, or (Predecessor) the plug's direct precedence predecessor in most
/// contact with it. Λ is (J M⁻¹ Jᵀ)⁻¹ of the move arm at the pre-insertion configuration with gripper and plug as
/// loads. Throws InputError when motion did not succeed or names parts the assembly lacks.
std::vector<InsertionTask> insertion_tasks(const planner::Assembly& assembly, const planner::PrecedenceResult& precedence,
                                           const planner::MotionResult& motion, const planner::Workcell& workcell,
                                           SocketMode mode, const InsertionSettings& settings);

/// The insertion tasks of one plan with what they refer to: its assembly (the part meshes), its workcell (the move
/// gripper) and a name for reports (the assembly folder's name).
struct InsertionSource {
  std::string name;
  const planner::Assembly* assembly = nullptr;
  const planner::Workcell* workcell = nullptr;
  std::vector<InsertionTask> tasks;
};

/// The static data of a set of insertion tasks, from one plan or several (a generalist trains on all of them),
/// built once and shared read-only by every environment: one distance field per socket part, one rigid body (plug,
/// hand and fingers) per task. The fine bands fill in as episodes touch them (thread-safe). The sources' assemblies
/// and workcells need not outlive it.
class InsertionScene {
 public:
  InsertionScene(const std::vector<InsertionSource>& sources, const InsertionSettings& settings,
                 planner::Executor& executor);
  /// One plan's tasks (named after its assembly folder).
  InsertionScene(const planner::Assembly& assembly, const planner::Workcell& workcell, std::vector<InsertionTask> tasks,
                 const InsertionSettings& settings, planner::Executor& executor);
  /// Every source's tasks, in order.
  const std::vector<InsertionTask>& tasks() const { return tasks_; }
  /// The name of the source a task came from.
  const std::string& source_of(std::size_t task) const { return source_names_.at(task_source_.at(task)); }
  const std::vector<std::string>& sources() const { return source_names_; }
  const InsertionSettings& settings() const { return settings_; }
  const RigidBody& body(std::size_t task) const { return bodies_.at(task); }
  /// The socket shapes of a task at their nominal (noise-free) poses; tags index socket_parts().
  const std::vector<StaticShape>& shapes(std::size_t task) const { return shapes_.at(task); }
  /// "source/part" of each part with a distance field.
  const std::vector<std::string>& socket_parts() const { return part_ids_; }
  /// Per-side clearance found at the assembled pose (m): the median gap between the plug's sides (where the
  /// socket's normal is within 30° of perpendicular to the insertion) and the socket, over the side points within
  /// 2 mm; −1 when no side is that close (the plug is not guided).
  double clearance(std::size_t task) const { return clearances_.at(task); }
  /// Bytes of the distance fields and the bodies' points now.
  std::size_t memory_bytes() const;

 private:
  InsertionSettings settings_;
  std::vector<InsertionTask> tasks_;
  std::vector<std::size_t> task_source_;
  std::vector<std::string> source_names_;
  std::vector<std::string> part_ids_;
  std::vector<std::unique_ptr<SignedDistanceField>> fields_;
  std::vector<RigidBody> bodies_;
  std::vector<std::vector<StaticShape>> shapes_;
  std::vector<double> clearances_;
};

/// What every environment reports after reset() or step(), arrays over the environments (row-major).
struct InsertionBatch {
  std::vector<float> observation;      ///< n×3: T(g_nom − p), the actor's input
  std::vector<float> state;            ///< n×6: [observation, T(g_real − p)], the critic's input
  std::vector<float> reward;           ///< n
  std::vector<std::uint8_t> done;      ///< n: the episode ended by time-out; observation and state are the next one's
  std::vector<float> final_state;      ///< n×6: where done, the critic state the episode ended in
  std::vector<std::uint8_t> success;   ///< n: where done, the episode's latched success
  std::vector<float> final_error;      ///< n: where done, |p − g_real| at the end, m
  /// Zeroed arrays for n environments with observations and states of these sizes (3 and 6 here).
  void assign(std::size_t n, int observation_size = 3, int state_size = 6) {
    observation.assign(n * observation_size, 0.0f);
    state.assign(n * state_size, 0.0f);
    reward.assign(n, 0.0f);
    done.assign(n, 0);
    final_state.assign(n * state_size, 0.0f);
    success.assign(n, 0);
    final_error.assign(n, 0.0f);
  }
};

/// N environments stepped together: environment i runs task (first + i) mod |tasks| and draws its socket noise from
/// (seed, first + i, episode), so each is deterministic whatever the executor. Not thread-safe itself; its steps
/// run on the executor.
class InsertionEnv {
 public:
  InsertionEnv(std::shared_ptr<const InsertionScene> scene, std::size_t count, std::uint64_t seed,
               std::size_t first = 0);
  ~InsertionEnv();
  std::size_t size() const;
  std::size_t task_of(std::size_t env) const;
  /// Starts a fresh episode in every environment.
  const InsertionBatch& reset(planner::Executor& executor);
  /// Starts episode `episode` (its socket noise) in every environment: what a run resumed at an episode boundary
  /// does, identical to having stepped there.
  const InsertionBatch& restart(std::uint64_t episode, planner::Executor& executor);
  /// The episode environment 0 is in (all environments run in step).
  std::uint64_t episode() const;
  /// The whole state of every environment (bodies, targets, contact caches, episode and step counters) and the last
  /// batch: restore() on environments of the same scene, count, seed and first continues bit for bit (a training
  /// checkpoint taken mid-episode). At an episode start it is only the counters and the batch (kilobytes: a
  /// checkpoint small enough to keep in a repository). restore throws InputError for a state of another count or
  /// shape.
  nlohmann::json state() const;
  const InsertionBatch& restore(const nlohmann::json& state);
  /// What the last reset(), restart() or step() reported.
  const InsertionBatch& batch() const;
  /// One action per environment (n×3, the policy's raw outputs), or nullptr for open loop.
  const InsertionBatch& step(const float* actions, planner::Executor& executor);
  /// Env-steps (actions) run so far and contact points tested (the cost of the physics).
  std::uint64_t env_steps() const;
  std::uint64_t points_tested() const;
  /// The plug's world pose and the socket displacement of one environment now (tests, viewers).
  Eigen::Isometry3d plug_pose(std::size_t env) const;
  Eigen::Vector3d socket_offset(std::size_t env) const;
  /// The contacts of one environment's last substep (tags index InsertionScene::socket_parts(); −1 is the table).
  const std::vector<Contact>& contacts(std::size_t env) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  void restore_envs(const nlohmann::json& envs);  // the bodies and contact caches of a mid-episode state
};

/// Maps observations (n×3) to raw actions (n×3); stochastic policies draw their noise from their own seeded
/// generator, so an evaluation is deterministic. Open loop ignores observations (act is not called).
class InsertionPolicy {
 public:
  virtual ~InsertionPolicy() = default;
  virtual std::string name() const = 0;
  virtual bool open_loop() const { return false; }
  virtual void act(const float* observations, std::size_t n, float* actions) = 0;
};

/// The reference's open-loop baseline: every action moves the target 5 mm·r̂ toward the planned goal.
class OpenLoopPolicy final : public InsertionPolicy {
 public:
  std::string name() const override { return "openloop"; }
  bool open_loop() const override { return true; }
  void act(const float*, std::size_t, float*) override {}
};

/// Adds N(0, σ_k²) noise to actions (n×3, row-major) from the SplitMix stream at `state`, which it advances: the
/// same numbers on every platform (the evaluation policies' action noise).
void add_action_noise(float* actions, std::size_t n, const Eigen::Vector3d& sigma, std::uint64_t& state);

/// Residual actions drawn from N(0, σ²) whatever the observation: what a policy explores before training (its mean
/// near 0, σ = 1), the baseline that shows what training adds.
class GaussianPolicy final : public InsertionPolicy {
 public:
  GaussianPolicy(double sigma, std::uint64_t seed) : sigma_(sigma), state_(seed) {}
  std::string name() const override { return "gaussian"; }
  void act(const float*, std::size_t n, float* actions) override;

 private:
  double sigma_;
  std::uint64_t state_;
};

/// The outcome of one task over its trials.
struct TaskEvaluation {
  std::size_t task = 0;
  std::size_t trials = 0, successes = 0;
  double mean_final_error = 0.0;  ///< m
  double rate() const { return trials ? static_cast<double>(successes) / trials : 0.0; }
};

/// An evaluation of one policy: `trials` episodes spread round-robin over the tasks (the reference's protocol: one
/// synchronised episode of that many environments).
struct InsertionEvaluation {
  std::string policy;
  std::size_t trials = 0, successes = 0;
  std::uint64_t seed = 0;
  std::vector<TaskEvaluation> tasks;
  double seconds = 0.0;  ///< wall time
  double rate() const { return trials ? static_cast<double>(successes) / trials : 0.0; }
};

/// The 95 % Wilson score interval of `successes` out of `trials`, as rates [low, high].
std::pair<double, double> wilson_interval(std::size_t successes, std::size_t trials);

/// Runs `trials` episodes of `policy` (environments of at most `batch` at a time). Throws Cancelled.
InsertionEvaluation evaluate_insertion(std::shared_ptr<const InsertionScene> scene, InsertionPolicy& policy,
                                       std::size_t trials, std::uint64_t seed, planner::Executor& executor,
                                       const planner::CancelToken& cancel, planner::ProgressSink& progress,
                                       std::size_t batch = 1024);

/// The `tandem.insertion/1` document: the settings, the tasks (pair, socket mode, clearance) and each evaluation's
/// per-task and total successes with 95 % intervals and mean final error.
nlohmann::json insertion_json(const InsertionScene& scene, const std::vector<InsertionEvaluation>& evaluations);

/// The summary of a `tandem.insertion/1` document: "text" (one line per evaluation: overall success and interval)
/// and per evaluation its rate.
nlohmann::json insertion_summary(const nlohmann::json& document);

}  // namespace tandem::sim
