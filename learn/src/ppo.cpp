// PPO on the batched insertion environment (docs/learning.md). Per epoch: a rollout of `horizon` steps of every
// environment with actions drawn from the current policy, generalised advantages with time-outs bootstrapped from
// the critic, then the actor's clipped-surrogate passes and the critic's clipped-value passes, each minibatch's
// gradient computed in parallel shards and summed in a fixed order (so the result does not depend on timing).
#include "tandem/learn/ppo.h"

#include <dlfcn.h>

#include <chrono>
#include <cmath>
#include <fstream>

#include "nets.h"
#include "tandem/learn/policy.h"
#include "tandem/planner/error.h"
#include "tandem/planner/random.h"
#include "policy_file.h"

namespace tandem::learn {

namespace fs = std::filesystem;
using detail::Actor;
using detail::Mlp;
using detail::RunningMeanStd;
using planner::InputError;

namespace {

// One thread per BLAS call: the shards already use the cores, and a threaded OpenBLAS under them oversubscribes.
void single_threaded_math() {
  torch::set_num_threads(1);
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
}

torch::Tensor rows(const std::vector<float>& v, std::int64_t n, std::int64_t width) {
  return torch::from_blob(const_cast<float*>(v.data()), {n, width}, torch::kFloat32).clone();
}

// A permutation of [0, n) from (seed, epoch, pass): Fisher–Yates on SplitMix.
std::vector<std::int64_t> permutation(std::int64_t n, std::uint64_t seed) {
  std::vector<std::int64_t> p(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = i;
  planner::SplitMix rng(seed);
  for (std::int64_t i = n - 1; i > 0; --i)
    std::swap(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(rng.below(static_cast<std::uint64_t>(i + 1)))]);
  return p;
}

std::uint64_t mix(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return planner::SplitMix(seed ^ (0x9E3779B97F4A7C15ull * (a + 1)) ^ (0xD1B54A32D192ED03ull * (b + 1))).next();
}

// Diagonal Gaussian log-density and entropy, summed over the action dimensions.
torch::Tensor log_prob(const torch::Tensor& a, const torch::Tensor& mu, const torch::Tensor& log_std) {
  return (-0.5 * ((a - mu) / log_std.exp()).pow(2) - log_std - 0.5 * std::log(2 * M_PI)).sum(-1);
}

// The insertion environments of a scene as a VecEnv.
class InsertionVecEnv final : public VecEnv {
 public:
  InsertionVecEnv(std::shared_ptr<const sim::InsertionScene> scene, std::size_t n, std::uint64_t seed)
      : scene_(scene), env_(std::move(scene), n, seed) {}
  std::size_t size() const override { return env_.size(); }
  int observation_size() const override { return 3; }
  int state_size() const override { return 6; }
  int action_size() const override { return 3; }
  int episode_steps() const override { return scene_->settings().episode_steps; }
  const sim::InsertionBatch& reset(planner::Executor& ex) override { return env_.reset(ex); }
  nlohmann::json save_state() const override { return env_.state(); }
  const sim::InsertionBatch& restore_state(const nlohmann::json& state) override { return env_.restore(state); }
  const sim::InsertionBatch& step(const float* a, planner::Executor& ex) override { return env_.step(a, ex); }
  const sim::InsertionBatch& batch() const override { return env_.batch(); }
  std::uint64_t episode() const override { return env_.episode(); }
  nlohmann::json fingerprint() const override {
    nlohmann::json tasks = nlohmann::json::array();
    for (std::size_t k = 0; k < scene_->tasks().size(); ++k) {
      const auto& t = scene_->tasks()[k];
      tasks.push_back({scene_->source_of(k), t.plug, t.socket, t.frame.start.x(), t.frame.start.y(),
                       t.frame.start.z(), t.frame.goal.x(), t.frame.goal.y(), t.frame.goal.z()});
    }
    return tasks;
  }

 private:
  std::shared_ptr<const sim::InsertionScene> scene_;
  sim::InsertionEnv env_;
};

}  // namespace

struct Trainer::Impl {
  std::shared_ptr<const sim::InsertionScene> scene;
  PpoSettings s;
  TrainOptions o;
  planner::Executor& executor;
  Actor actor{nullptr};
  Mlp critic{nullptr};
  std::vector<Actor> actor_shards;
  std::vector<Mlp> critic_shards;
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  std::unique_ptr<VecEnv> env_ptr;
  VecEnv& env;
  const int n_obs, n_state, n_act;
  RunningMeanStd obs_norm{n_obs}, state_norm{n_state}, value_norm{1};
  std::uint64_t epoch = 0, total_epochs = 0;
  std::vector<TrainRecord> log;
  double seconds_before = 0.0;  // wall time of the runs before a resume
  std::uint64_t resumed_steps = 0;
  bool paused = false;
  nlohmann::json fingerprint;

  Impl(std::shared_ptr<const sim::InsertionScene> sc, std::unique_ptr<VecEnv> e, PpoSettings st, TrainOptions op,
       planner::Executor& ex)
      : scene(std::move(sc)), s(std::move(st)), o(std::move(op)), executor(ex),
        env_ptr(e ? std::move(e) : std::make_unique<InsertionVecEnv>(scene, s.envs, o.seed)), env(*env_ptr),
        n_obs(env.observation_size()), n_state(env.state_size()), n_act(env.action_size()) {
    s.envs = env.size();
    if (s.envs * static_cast<std::size_t>(s.horizon) < static_cast<std::size_t>(s.minibatch))
      throw InputError("train: envs × horizon (" + std::to_string(s.envs * s.horizon) + ") is below the minibatch (" +
                       std::to_string(s.minibatch) + ")");
    if (o.shards < 1) o.shards = 1;
    single_threaded_math();
    torch::manual_seed(o.seed);
    actor = Actor(n_obs, s.hidden, n_act);
    critic = Mlp(n_state, s.hidden, 1);
    for (std::size_t k = 0; k < o.shards; ++k) {
      actor_shards.push_back(Actor(n_obs, s.hidden, n_act));
      critic_shards.push_back(Mlp(n_state, s.hidden, 1));
    }
    actor_opt = std::make_unique<torch::optim::Adam>(actor->parameters(), torch::optim::AdamOptions(s.learning_rate));
    critic_opt =
        std::make_unique<torch::optim::Adam>(critic->parameters(), torch::optim::AdamOptions(s.critic_learning_rate));
    const std::uint64_t per_epoch = s.envs * static_cast<std::uint64_t>(s.horizon);
    total_epochs = std::max<std::uint64_t>(1, (o.steps + per_epoch - 1) / per_epoch);
    fingerprint = {{"tasks", env.fingerprint()}, {"seed", o.seed}, {"envs", s.envs}, {"horizon", s.horizon},
                   {"minibatch", s.minibatch}, {"epochs", s.epochs}, {"steps", o.steps}, {"shards", o.shards},
                   {"hidden", s.hidden}};
  }

  std::uint64_t steps() const { return epoch * s.envs * static_cast<std::uint64_t>(s.horizon); }

  // One gradient step on a minibatch: `loss(shard, rows)` is the sum of the shard's per-sample losses divided by
  // the minibatch size (so the shards' losses sum to the minibatch mean); shard gradients are summed in order.
  template <class Net, class Loss>
  double sharded_step(Net& master, std::vector<Net>& shards, torch::optim::Adam& opt,
                      const torch::Tensor& index, double grad_norm, Loss&& loss) {
    const std::int64_t m = index.size(0);
    const std::size_t n = std::min<std::size_t>(shards.size(), static_cast<std::size_t>(m));
    std::vector<double> part(n, 0.0);
    executor.parallel_for(n, [&](std::size_t k) {
      const std::int64_t lo = m * static_cast<std::int64_t>(k) / static_cast<std::int64_t>(n);
      const std::int64_t hi = m * static_cast<std::int64_t>(k + 1) / static_cast<std::int64_t>(n);
      Net& net = shards[k];
      detail::copy_parameters(*net, *master);
      net->zero_grad();
      torch::Tensor l = loss(net, index.slice(0, lo, hi), static_cast<double>(m));
      l.backward();
      part[k] = l.item<double>();
    });
    opt.zero_grad();
    {
      torch::NoGradGuard guard;
      auto params = master->parameters();
      for (std::size_t i = 0; i < params.size(); ++i) {
        torch::Tensor g = torch::zeros_like(params[i]);
        for (std::size_t k = 0; k < n; ++k) g += shards[k]->parameters()[i].grad();
        params[i].mutable_grad() = g;
      }
    }
    if (grad_norm > 0) torch::nn::utils::clip_grad_norm_(master->parameters(), grad_norm);
    opt.step();
    double total = 0;
    for (double p : part) total += p;
    return total;
  }

  TrainRecord run_epoch(const planner::CancelToken& cancel) {
    const std::int64_t n = static_cast<std::int64_t>(s.envs), h = s.horizon;
    torch::Tensor obs = torch::empty({h, n, n_obs}), state = torch::empty({h, n, n_state});
    torch::Tensor act = torch::empty({h, n, n_act}), logp = torch::empty({h, n}), value = torch::empty({h, n});
    torch::Tensor reward = torch::empty({h, n}), done = torch::empty({h, n});
    auto gen = at::make_generator<at::CPUGeneratorImpl>(mix(o.seed, epoch, 1));
    const sim::InsertionBatch* b = &env.batch();
    std::uint64_t episodes = 0, successes = 0;
    std::vector<float> action(static_cast<std::size_t>(n * n_act));
    auto values_of = [&](const torch::Tensor& st) {
      return value_norm.denormalize(critic->forward(state_norm.normalize(st, s.obs_clip))).squeeze(-1);
    };
    for (std::int64_t t = 0; t < h; ++t) {
      cancel.throw_if_cancelled();
      torch::NoGradGuard guard;
      obs[t] = rows(b->observation, n, n_obs);
      state[t] = rows(b->state, n, n_state);
      const torch::Tensor mu = actor->forward(obs_norm.normalize(obs[t], s.obs_clip));
      const torch::Tensor a = mu + actor->log_std.exp() * torch::randn({n, n_act}, gen);
      act[t] = a;
      logp[t] = log_prob(a, mu, actor->log_std);
      value[t] = values_of(state[t]);
      std::memcpy(action.data(), a.contiguous().data_ptr<float>(), action.size() * sizeof(float));
      b = &env.step(action.data(), executor);
      torch::Tensor r = rows(b->reward, n, 1).squeeze(-1);
      torch::Tensor d = torch::zeros({n});
      std::vector<std::int64_t> ended;
      for (std::int64_t i = 0; i < n; ++i)
        if (b->done[static_cast<std::size_t>(i)]) {
          ended.push_back(i);
          d[i] = 1.0f;
          ++episodes;
          successes += b->success[static_cast<std::size_t>(i)];
        }
      if (!ended.empty()) {
        // Every episode ends by time-out: bootstrap from the critic's value of the state it ended in.
        const torch::Tensor idx = torch::tensor(ended, torch::kInt64);
        const torch::Tensor final_value = values_of(rows(b->final_state, n, n_state).index_select(0, idx));
        r.index_add_(0, idx, s.gamma * final_value);
      }
      reward[t] = r;
      done[t] = d;
    }
    // Generalised advantages.
    torch::Tensor next_value;
    {
      torch::NoGradGuard guard;
      next_value = values_of(rows(b->state, n, n_state));
    }
    torch::Tensor adv = torch::zeros({h, n}), last = torch::zeros({n});
    for (std::int64_t t = h - 1; t >= 0; --t) {
      const torch::Tensor cont = 1.0 - done[t];
      const torch::Tensor nv = t + 1 < h ? value[t + 1] : next_value;
      const torch::Tensor delta = reward[t] + s.gamma * nv * cont - value[t];
      last = delta + s.gamma * s.lambda * cont * last;
      adv[t] = last;
    }
    const torch::Tensor returns = (adv + value).reshape({-1, 1});
    value_norm.update(returns);
    const torch::Tensor returns_n = value_norm.normalize(returns, 1e9).squeeze(-1).to(torch::kFloat32);
    const torch::Tensor old_value_n = value_norm.normalize(value.reshape({-1, 1}), 1e9).squeeze(-1).to(torch::kFloat32);
    torch::Tensor flat_adv = adv.reshape({-1});
    flat_adv = (flat_adv - flat_adv.mean()) / (flat_adv.std() + 1e-8);
    const torch::Tensor obs_n = obs_norm.normalize(obs.reshape({-1, n_obs}), s.obs_clip).to(torch::kFloat32);
    const torch::Tensor state_n = state_norm.normalize(state.reshape({-1, n_state}), s.obs_clip).to(torch::kFloat32);
    const torch::Tensor flat_act = act.reshape({-1, n_act}), flat_logp = logp.reshape({-1});
    const std::int64_t batch = n * h;

    // Actor: clipped surrogate, entropy bonus, bounds penalty on the mean.
    double actor_loss = 0, entropy = 0;
    int actor_steps = 0;
    for (int pass = 0; pass < s.epochs; ++pass) {
      const auto perm = permutation(batch, mix(o.seed, epoch, 100 + pass));
      for (std::int64_t at = 0; at + s.minibatch <= batch; at += s.minibatch) {
        cancel.throw_if_cancelled();
        const torch::Tensor index =
            torch::tensor(std::vector<std::int64_t>(perm.begin() + at, perm.begin() + at + s.minibatch), torch::kInt64);
        actor_loss += sharded_step(actor, actor_shards, *actor_opt, index, 0.0,
                                   [&](Actor& net, const torch::Tensor& rows_idx, double m) {
                                     const torch::Tensor o_mb = obs_n.index_select(0, rows_idx);
                                     const torch::Tensor mu = net->forward(o_mb);
                                     const torch::Tensor lp = log_prob(flat_act.index_select(0, rows_idx), mu, net->log_std);
                                     const torch::Tensor ratio = (lp - flat_logp.index_select(0, rows_idx)).exp();
                                     const torch::Tensor a = flat_adv.index_select(0, rows_idx);
                                     const torch::Tensor surrogate =
                                         torch::max(-a * ratio, -a * ratio.clamp(1 - s.clip, 1 + s.clip));
                                     const torch::Tensor ent_each =
                                         (0.5 + 0.5 * std::log(2 * M_PI) + net->log_std).sum().expand({rows_idx.size(0)});
                                     const torch::Tensor bound = ((mu - s.soft_bound).clamp_min(0).pow(2) +
                                                                  (mu + s.soft_bound).clamp_max(0).pow(2))
                                                                     .sum(-1);
                                     return (surrogate - s.entropy * ent_each + s.bounds_loss * bound).sum() / m;
                                   });
        entropy += (0.5 + 0.5 * std::log(2 * M_PI) + actor->log_std).sum().item<double>();
        ++actor_steps;
      }
    }
    // Critic: clipped value loss on the normalised returns, gradients clipped, learning rate decaying to zero.
    const double frac = 1.0 - static_cast<double>(epoch) / static_cast<double>(total_epochs);
    for (auto& group : critic_opt->param_groups())
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(s.critic_learning_rate * std::max(0.0, frac));
    double critic_loss = 0;
    int critic_steps = 0;
    for (int pass = 0; pass < s.critic_epochs; ++pass) {
      const auto perm = permutation(batch, mix(o.seed, epoch, 200 + pass));
      for (std::int64_t at = 0; at + s.critic_minibatch <= batch; at += s.critic_minibatch) {
        cancel.throw_if_cancelled();
        const torch::Tensor index = torch::tensor(
            std::vector<std::int64_t>(perm.begin() + at, perm.begin() + at + s.critic_minibatch), torch::kInt64);
        critic_loss += sharded_step(critic, critic_shards, *critic_opt, index, s.critic_grad_norm,
                                    [&](Mlp& net, const torch::Tensor& rows_idx, double m) {
                                      const torch::Tensor v = net->forward(state_n.index_select(0, rows_idx)).squeeze(-1);
                                      const torch::Tensor old = old_value_n.index_select(0, rows_idx);
                                      const torch::Tensor ret = returns_n.index_select(0, rows_idx);
                                      const torch::Tensor clipped = old + (v - old).clamp(-s.clip, s.clip);
                                      return torch::max((v - ret).pow(2), (clipped - ret).pow(2)).sum() / m;
                                    });
        ++critic_steps;
      }
    }
    // The input normalisers take this epoch's data now, so rollout and updates of an epoch saw the same ones.
    obs_norm.update(obs.reshape({-1, n_obs}));
    state_norm.update(state.reshape({-1, n_state}));
    ++epoch;
    TrainRecord rec;
    rec.steps = steps();
    rec.episodes = episodes;
    rec.success_rate = episodes ? static_cast<double>(successes) / episodes : 0.0;
    rec.mean_reward = reward.mean().item<double>();  // includes the bootstrap at time-outs
    rec.actor_loss = actor_steps ? actor_loss / actor_steps : 0.0;
    rec.critic_loss = critic_steps ? critic_loss / critic_steps : 0.0;
    rec.entropy = actor_steps ? entropy / actor_steps : 0.0;
    rec.sigma = actor->log_std.exp().mean().item<double>();
    return rec;
  }

  // After an epoch the run's whole state is the networks, optimisers, normalisers, counters and the environments'
  // state (mid-episode as a rule): the checkpoint holds all of it.
  void save_checkpoint(double seconds) const {
    torch::serialize::OutputArchive archive;
    const auto put = [&](const std::string& prefix, const torch::nn::Module& m) {
      for (const auto& p : m.named_parameters()) archive.write(prefix + p.key(), p.value());
    };
    put("actor.", *actor);
    put("critic.", *critic);
    torch::serialize::OutputArchive actor_state, critic_state;
    actor_opt->save(actor_state);
    critic_opt->save(critic_state);
    archive.write("actor_opt", actor_state);
    archive.write("critic_opt", critic_state);
    for (const auto& [name, norm] : {std::pair<const char*, const RunningMeanStd*>{"obs", &obs_norm},
                                     {"state", &state_norm}, {"value", &value_norm}}) {
      archive.write(std::string(name) + ".mean", norm->mean);
      archive.write(std::string(name) + ".var", norm->var);
      archive.write(std::string(name) + ".count", torch::tensor(norm->count, torch::kFloat64));
    }
    nlohmann::json meta = {{"fingerprint", fingerprint}, {"epoch", epoch},
                           {"seconds", seconds}, {"log", nlohmann::json::array()}};
    for (const auto& r : log)
      meta["log"].push_back({r.steps, r.episodes, r.success_rate, r.mean_reward, r.actor_loss, r.critic_loss,
                             r.entropy, r.sigma, r.seconds});
    archive.write("meta", c10::IValue(meta.dump()));
    std::vector<std::uint8_t> env_state = nlohmann::json::to_cbor(env.save_state());
    archive.write("env", torch::from_blob(env_state.data(), {static_cast<std::int64_t>(env_state.size())},
                                          torch::kUInt8).clone());
    const fs::path tmp = o.checkpoint.string() + ".tmp";
    if (!o.checkpoint.parent_path().empty()) fs::create_directories(o.checkpoint.parent_path());
    archive.save_to(tmp.string());
    fs::rename(tmp, o.checkpoint);
  }

  void load_checkpoint() {
    torch::serialize::InputArchive archive;
    try {
      archive.load_from(o.checkpoint.string());
    } catch (const c10::Error& e) {
      throw InputError(o.checkpoint.string() + ": not a training checkpoint (" + e.what_without_backtrace() + ")");
    }
    c10::IValue meta_value;
    archive.read("meta", meta_value);
    const nlohmann::json meta = nlohmann::json::parse(meta_value.toStringRef());
    if (meta.at("fingerprint") != fingerprint)
      throw InputError(o.checkpoint.string() + ": the checkpoint belongs to another training run (other plans, "
                       "settings or seed); remove it or name another --out");
    torch::NoGradGuard guard;
    const auto get = [&](const std::string& prefix, torch::nn::Module& m) {
      for (auto& p : m.named_parameters()) {
        torch::Tensor t;
        archive.read(prefix + p.key(), t);
        p.value().copy_(t);
      }
    };
    get("actor.", *actor);
    get("critic.", *critic);
    torch::serialize::InputArchive actor_state, critic_state;
    archive.read("actor_opt", actor_state);
    archive.read("critic_opt", critic_state);
    actor_opt->load(actor_state);
    critic_opt->load(critic_state);
    for (auto [name, norm] : {std::pair<const char*, RunningMeanStd*>{"obs", &obs_norm}, {"state", &state_norm},
                              {"value", &value_norm}}) {
      torch::Tensor count;
      archive.read(std::string(name) + ".mean", norm->mean);
      archive.read(std::string(name) + ".var", norm->var);
      archive.read(std::string(name) + ".count", count);
      norm->count = count.item<double>();
    }
    epoch = meta.at("epoch").get<std::uint64_t>();
    resumed_steps = steps();
    seconds_before = meta.at("seconds").get<double>();
    log.clear();
    for (const auto& r : meta.at("log"))
      log.push_back({r[0].get<std::uint64_t>(), r[1].get<std::uint64_t>(), r[2].get<double>(), r[3].get<double>(),
                     r[4].get<double>(), r[5].get<double>(), r[6].get<double>(), r[7].get<double>(),
                     r[8].get<double>()});
    torch::Tensor env_state;
    try {
      archive.read("env", env_state);
    } catch (const c10::Error&) {
      throw InputError(o.checkpoint.string() + ": written by an older tandem, without the environments' state; "
                       "remove it to train afresh");
    }
    env_state = env_state.contiguous();
    const std::uint8_t* bytes = env_state.data_ptr<std::uint8_t>();
    env.restore_state(nlohmann::json::from_cbor(bytes, bytes + env_state.numel()));
  }
};

Trainer::Trainer(std::shared_ptr<const sim::InsertionScene> scene, PpoSettings settings, TrainOptions options,
                 planner::Executor& executor)
    : impl_(std::make_unique<Impl>(std::move(scene), nullptr, std::move(settings), std::move(options), executor)) {}

Trainer::Trainer(std::unique_ptr<VecEnv> env, PpoSettings settings, TrainOptions options, planner::Executor& executor)
    : impl_(std::make_unique<Impl>(nullptr, std::move(env), std::move(settings), std::move(options), executor)) {}

Trainer::~Trainer() = default;

void Trainer::run(const planner::CancelToken& cancel, const std::function<void(const TrainRecord&)>& on_epoch) {
  Impl& m = *impl_;
  if (!m.o.checkpoint.empty() && fs::exists(m.o.checkpoint)) {
    m.load_checkpoint();
  } else if (m.epoch == 0) {
    m.env.reset(m.executor);
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return m.seconds_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  double last_checkpoint = elapsed();
  const double started = elapsed();
  m.paused = false;
  while (m.epoch < m.total_epochs) {
    TrainRecord rec = m.run_epoch(cancel);
    rec.seconds = elapsed();
    m.log.push_back(rec);
    if (on_epoch) on_epoch(rec);
    const bool final = m.epoch == m.total_epochs;
    const bool episode_start = m.epoch * static_cast<std::uint64_t>(m.s.horizon) %
                                   static_cast<std::uint64_t>(m.env.episode_steps()) == 0;
    const bool pause = !final && m.o.pause_after_seconds > 0 && episode_start &&
                       rec.seconds - started >= m.o.pause_after_seconds;
    if (!m.o.checkpoint.empty() && (final || pause || rec.seconds - last_checkpoint >= m.o.checkpoint_seconds)) {
      m.save_checkpoint(rec.seconds);
      last_checkpoint = rec.seconds;
    }
    if (pause) {
      m.paused = true;
      return;
    }
  }
}

bool Trainer::paused() const { return impl_->paused; }

std::uint64_t Trainer::steps() const { return impl_->steps(); }
std::uint64_t Trainer::resumed_from() const { return impl_->resumed_steps; }
const std::vector<TrainRecord>& Trainer::log() const { return impl_->log; }

std::vector<float> Trainer::action_mean(const std::vector<float>& observations) const {
  torch::NoGradGuard guard;
  const std::int64_t n = static_cast<std::int64_t>(observations.size() / impl_->n_obs);
  const torch::Tensor mu =
      impl_->actor->forward(impl_->obs_norm.normalize(rows(observations, n, impl_->n_obs), impl_->s.obs_clip).to(torch::kFloat32))
          .contiguous();
  return std::vector<float>(mu.data_ptr<float>(), mu.data_ptr<float>() + mu.numel());
}

std::vector<float> Trainer::parameters() const {
  std::vector<float> out;
  for (const torch::nn::Module* m : {static_cast<const torch::nn::Module*>(impl_->actor.get()),
                                     static_cast<const torch::nn::Module*>(impl_->critic.get())})
    for (const auto& p : m->parameters()) {
      const torch::Tensor t = p.detach().contiguous().to(torch::kFloat32);
      out.insert(out.end(), t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    }
  for (const RunningMeanStd* n : {&impl_->obs_norm, &impl_->state_norm, &impl_->value_norm}) {
    const torch::Tensor t = torch::cat({n->mean, n->var}).to(torch::kFloat32).contiguous();
    out.insert(out.end(), t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
  }
  return out;
}

void Trainer::save_policy(const fs::path& dir, const nlohmann::json& provenance) const {
  const Impl& m = *impl_;
  if (!m.scene) throw InputError("save_policy: only a policy trained on an insertion scene has a policy file");
  detail::PolicyWeights w;
  for (const auto& layer : m.actor->mlp->layers) {
    w.weights.push_back(layer->weight.detach().clone());
    w.biases.push_back(layer->bias.detach().clone());
  }
  w.log_std = m.actor->log_std.detach().clone();
  w.obs_mean = m.obs_norm.mean.to(torch::kFloat32);
  w.obs_var = m.obs_norm.var.to(torch::kFloat32);
  w.obs_clip = m.s.obs_clip;
  nlohmann::json info = detail::policy_json(*m.scene, m.s.hidden, w, m.s.obs_clip);
  nlohmann::json prov = provenance;
  prov["steps"] = m.steps();
  prov["epochs"] = m.epoch;
  prov["seconds"] = m.log.empty() ? 0.0 : m.log.back().seconds;
  prov["ppo"] = {{"envs", m.s.envs}, {"horizon", m.s.horizon}, {"minibatch", m.s.minibatch}, {"epochs", m.s.epochs},
                 {"gamma", m.s.gamma}, {"lambda", m.s.lambda}, {"learning_rate", m.s.learning_rate},
                 {"clip", m.s.clip}, {"entropy", m.s.entropy}, {"bounds_loss", m.s.bounds_loss},
                 {"critic_learning_rate", m.s.critic_learning_rate}, {"critic_minibatch", m.s.critic_minibatch},
                 {"critic_epochs", m.s.critic_epochs}, {"critic_grad_norm", m.s.critic_grad_norm},
                 {"shards", m.o.shards}};
  prov["curve"] = detail::success_curve(m.log);
  info["name"] = prov.value("name", dir.filename().string());
  info["provenance"] = prov;
  detail::write_policy(dir, w, info);
}

}  // namespace tandem::learn
