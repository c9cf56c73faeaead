#pragma once
// PPO for the insertion policies (paper §4, docs/learning.md): the reference's rl_games settings — an MLP actor with a
// state-independent log σ, an asymmetric critic on the privileged state, observation, value and advantage
// normalisation, clipped surrogate, entropy and bounds terms, time-outs bootstrapped — on the batched insertion
// environment, on CPU. Deterministic for a given seed and shard count. libtorch stays behind this header.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/sim/insertion.h"

namespace tandem::learn {

/// The reference's PPO settings (docs/learning.md; rl_games' a2c_continuous with a central value network).
struct PpoSettings {
  std::size_t envs = 1024;          ///< environments stepped together
  int horizon = 32;                 ///< steps per environment per epoch
  int minibatch = 512;              ///< actor minibatch
  int epochs = 8;                   ///< actor passes over each epoch's batch
  double gamma = 0.99, lambda = 0.95;
  double learning_rate = 1e-4;      ///< actor, fixed
  double clip = 0.2;                ///< surrogate and value clipping
  double entropy = 3e-3;            ///< entropy bonus
  double bounds_loss = 1e-4;        ///< penalty on the action mean beyond ±soft_bound
  double soft_bound = 1.1;
  double critic_learning_rate = 3e-4;  ///< decays linearly to 0 over the run
  int critic_minibatch = 256;
  int critic_epochs = 4;
  double critic_grad_norm = 1.0;    ///< the critic's gradients are clipped to this norm
  std::vector<int> hidden{256, 128, 64};  ///< both networks, ELU
  double obs_clip = 5.0;            ///< normalised inputs are clamped to ±this
};

/// A batch of environments PPO trains on: per environment an observation (the actor's input), a privileged state
/// (the critic's), continuous actions; every episode ends by time-out after episode_steps() actions, all in step.
/// sim::InsertionBatch carries what a step reports. Deterministic given its seed; steps run on the executor.
class VecEnv {
 public:
  virtual ~VecEnv() = default;
  virtual std::size_t size() const = 0;
  virtual int observation_size() const = 0;
  virtual int state_size() const = 0;
  virtual int action_size() const = 0;
  virtual int episode_steps() const = 0;
  virtual const sim::InsertionBatch& reset(planner::Executor& executor) = 0;
  /// The whole state of the environments, and back (a checkpoint taken at any epoch): a run restored from it
  /// continues bit for bit. restore_state throws InputError for a state that is not of these environments.
  virtual nlohmann::json save_state() const = 0;
  virtual const sim::InsertionBatch& restore_state(const nlohmann::json& state) = 0;
  virtual const sim::InsertionBatch& step(const float* actions, planner::Executor& executor) = 0;
  virtual const sim::InsertionBatch& batch() const = 0;
  virtual std::uint64_t episode() const = 0;
  /// What identifies the environments (tasks, settings) in a checkpoint's fingerprint.
  virtual nlohmann::json fingerprint() const = 0;
};

/// A training run's budget and bookkeeping.
struct TrainOptions {
  std::uint64_t steps = 49'152'000;  ///< env-steps (the reference's 1500 epochs of 1024 × 32); rounded up to epochs
  std::uint64_t seed = 0;
  std::filesystem::path checkpoint;  ///< resumed from when it exists; written after epochs (empty: none)
  double checkpoint_seconds = 180.0; ///< at least this long between checkpoints (0: after every epoch)
  std::size_t shards = 2;            ///< each minibatch's gradient is computed in this many parallel shards
  /// > 0: once this process has trained this long (s), stop at the next epoch that ends at an episode start and
  /// checkpoint there (kilobytes, not the mid-episode contact caches): a run that trains across sessions.
  double pause_after_seconds = 0.0;
};

/// One epoch of training: env-steps so far, the episodes that ended in it and their success rate, the mean reward
/// per step, the losses and the policy's σ.
struct TrainRecord {
  std::uint64_t steps = 0;
  std::uint64_t episodes = 0;
  double success_rate = 0.0;
  double mean_reward = 0.0;
  double actor_loss = 0.0, critic_loss = 0.0, entropy = 0.0;
  double sigma = 0.0;    ///< mean σ of the action distribution
  double seconds = 0.0;  ///< wall time of the run so far (resumed runs count from their start)
};

/// PPO on an insertion scene, or on any VecEnv. Not thread-safe; runs its environments and gradient shards on the
/// executor.
class Trainer {
 public:
  /// Trains on settings.envs insertion environments of the scene.
  Trainer(std::shared_ptr<const sim::InsertionScene> scene, PpoSettings settings, TrainOptions options,
          planner::Executor& executor);
  /// Trains on `env` (settings.envs becomes its size). save_policy needs an insertion scene.
  Trainer(std::unique_ptr<VecEnv> env, PpoSettings settings, TrainOptions options, planner::Executor& executor);
  ~Trainer();
  /// Trains until options.steps, resuming from options.checkpoint when it exists (throws InputError when it belongs
  /// to another run: other tasks, settings or seed). Calls `on_epoch` after every epoch. Throws Cancelled when
  /// `cancel` fires (between epochs, or between minibatches).
  void run(const planner::CancelToken& cancel, const std::function<void(const TrainRecord&)>& on_epoch = {});
  std::uint64_t steps() const;
  /// Whether the last run() stopped before the budget for options.pause_after_seconds.
  bool paused() const;
  /// The env-steps of the checkpoint the last run() resumed from (0 when it started afresh).
  std::uint64_t resumed_from() const;
  /// Every epoch's record so far (resumed runs include those before the checkpoint).
  const std::vector<TrainRecord>& log() const;
  /// Writes POLICY_DIR/policy.pt (insertion scenes only) (TorchScript: the actor with its observation normaliser; forward(obs[n, 3]) gives
  /// the action mean, std() the σ) and policy.json (conventions, settings, `provenance`, the success curve).
  void save_policy(const std::filesystem::path& dir, const nlohmann::json& provenance) const;
  /// The actor's action means (n×3) for observations (n×3), row-major, through its observation normaliser.
  std::vector<float> action_mean(const std::vector<float>& observations) const;
  /// The actor's and critic's parameters and normalisers, flattened in a fixed order (to compare runs).
  std::vector<float> parameters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tandem::learn
