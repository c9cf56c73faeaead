// The insertion policies (docs/learning.md): PPO learns on a small insertion, policy.pt is the trainer's actor for
// plain libtorch, training is deterministic and a resumed run ends where an uninterrupted one does, and `tandem
// train` writes a policy folder that `tandem evaluate --policy` runs.
#include <gtest/gtest.h>
#include <fstream>
#include <torch/script.h>

#include <nlohmann/json.hpp>

#include "insertion_scenes.h"
#include "tandem/learn/policy.h"
#include "tandem/pipeline/insertion.h"
#include "tandem/learn/ppo.h"
#include "tandem/planner/error.h"
#include "tandem/planner/random.h"
#include "test_helpers.h"

using namespace tandem::learn;
using namespace tandem::planner;
using tandem::sim::InsertionBatch;
using tandem::sim::InsertionSettings;
using tandem::test::PegScene;

namespace {

// A small, fast run on the aligned peg: episodes of 32 actions, 16 environments, one minibatch per pass.
struct SmallRun {
  PpoSettings ppo;
  TrainOptions options;
  InsertionSettings settings;
  SmallRun() {
    ppo.envs = 16;
    ppo.minibatch = 256;
    ppo.critic_minibatch = 256;
    ppo.hidden = {32, 32};
    settings.episode_steps = 32;
    options.steps = 4 * 16 * 32;
    options.checkpoint_seconds = 0.0;
  }
};

std::vector<float> random_observations(std::size_t n, std::uint64_t seed) {
  SplitMix rng(seed);
  std::vector<float> obs(3 * n);
  for (float& x : obs) x = static_cast<float>(0.04 * rng.uniform() - 0.02);
  return obs;
}

// A small control task with a known best return: a point in 3-D steered by velocity commands (0.1 m per unit action,
// clamped to ±1) to a goal drawn per episode in [−0.5, 0.5]³; it observes goal − position; reward −|goal − position|
// per step; 32 steps per episode. The best policy goes straight at full speed.
class PointMass final : public VecEnv {
 public:
  PointMass(std::size_t n, std::uint64_t seed) : n_(n), seed_(seed), pos_(3 * n), goal_(3 * n) {}
  std::size_t size() const override { return n_; }
  int observation_size() const override { return 3; }
  int state_size() const override { return 3; }
  int action_size() const override { return 3; }
  int episode_steps() const override { return 32; }
  const InsertionBatch& reset(Executor&) override {
    episode_ = 0;
    t_ = 0;
    b_.assign(n_, 3, 3);
    for (std::size_t i = 0; i < n_; ++i) start(i);
    return b_;
  }
  const InsertionBatch& step(const float* a, Executor&) override {
    ++t_;
    for (std::size_t i = 0; i < n_; ++i) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        pos_[3 * i + k] += 0.1 * std::clamp(static_cast<double>(a[3 * i + k]), -1.0, 1.0);
        d2 += std::pow(goal_[3 * i + k] - pos_[3 * i + k], 2);
      }
      b_.reward[i] = static_cast<float>(-std::sqrt(d2));
      b_.done[i] = t_ == 32;
      observe(i);
      if (b_.done[i]) {
        std::copy(b_.state.begin() + 3 * i, b_.state.begin() + 3 * i + 3, b_.final_state.begin() + 3 * i);
        b_.success[i] = std::sqrt(d2) < 0.05;
        b_.final_error[i] = static_cast<float>(std::sqrt(d2));
      }
    }
    if (t_ == 32) {
      ++episode_;
      t_ = 0;
      for (std::size_t i = 0; i < n_; ++i) start(i);
    }
    return b_;
  }
  const InsertionBatch& batch() const override { return b_; }
  std::uint64_t episode() const override { return episode_; }
  nlohmann::json fingerprint() const override { return "point mass"; }
  nlohmann::json save_state() const override {
    return {{"pos", pos_}, {"goal", goal_}, {"episode", episode_}, {"t", t_}, {"observation", b_.observation},
            {"state", b_.state}};
  }
  const InsertionBatch& restore_state(const nlohmann::json& j) override {
    b_.assign(n_, 3, 3);
    pos_ = j.at("pos").get<std::vector<double>>();
    goal_ = j.at("goal").get<std::vector<double>>();
    episode_ = j.at("episode");
    t_ = j.at("t");
    b_.observation = j.at("observation").get<std::vector<float>>();
    b_.state = j.at("state").get<std::vector<float>>();
    return b_;
  }

 private:
  void start(std::size_t i) {
    SplitMix rng(seed_ * 1000003 + episode_ * 7919 + i);
    for (int k = 0; k < 3; ++k) {
      pos_[3 * i + k] = 0;
      goal_[3 * i + k] = rng.uniform() - 0.5;
    }
    observe(i);
  }
  void observe(std::size_t i) {
    for (int k = 0; k < 3; ++k)
      b_.observation[3 * i + k] = b_.state[3 * i + k] = static_cast<float>(goal_[3 * i + k] - pos_[3 * i + k]);
  }
  std::size_t n_;
  std::uint64_t seed_, episode_ = 0;
  int t_ = 0;
  std::vector<double> pos_, goal_;
  InsertionBatch b_;
};

// The mean reward per step of a deterministic policy on the point mass (its first 8 episodes).
template <class Policy>
double point_mass_return(Policy&& policy) {
  SerialExecutor serial;
  PointMass env(256, 99);
  const InsertionBatch* b = &env.reset(serial);
  double total = 0;
  for (int t = 0; t < 8 * 32; ++t) {
    const std::vector<float> a = policy(b->observation);
    b = &env.step(a.data(), serial);
    for (float r : b->reward) total += r;
  }
  return total / (8 * 32 * 256);
}

}  // namespace

TEST(Ppo, ReachesTheBestReturnOfASmallControlTask) {
  // Going straight at full speed, and standing still, bound what a policy can get.
  const double best = point_mass_return([](const std::vector<float>& obs) {
    std::vector<float> a(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) a[i] = std::clamp(10.0f * obs[i], -1.0f, 1.0f);
    return a;
  });
  const double still = point_mass_return([](const std::vector<float>& obs) { return std::vector<float>(obs.size(), 0.0f); });
  PpoSettings ppo;
  ppo.hidden = {64, 64};
  TrainOptions options;
  options.steps = 150 * 256 * 32;
  ThreadPoolExecutor pool(2);
  Trainer trainer(std::make_unique<PointMass>(256, 1), ppo, options, pool);
  trainer.run(CancelToken());
  const double learned = point_mass_return([&](const std::vector<float>& obs) { return trainer.action_mean(obs); });
  // Within a tenth of the gap between standing still and the best.
  EXPECT_GT(learned, best - 0.1 * (best - still)) << "best " << best << ", still " << still << ", learned " << learned;
  EXPECT_LT(trainer.log().back().sigma, trainer.log().front().sigma) << "it became surer";
}

TEST(PolicyFile, LoadedByLibtorchAloneGivesTheTrainersActions) {
  tandem::test::TempDir tmp;
  SmallRun run;
  const PegScene s(0.0, run.settings);
  ThreadPoolExecutor pool(2);
  Trainer trainer(s.scene, run.ppo, run.options, pool);
  trainer.run(CancelToken());
  trainer.save_policy(tmp / "policy", {{"name", "peg-test"}});

  const std::vector<float> obs = random_observations(64, 7);
  const std::vector<float> expected = trainer.action_mean(obs);
  // Plain libtorch, nothing of tandem: the TorchScript module's forward and std.
  torch::jit::Module m = torch::jit::load((tmp / "policy" / "policy.pt").string());
  const torch::Tensor in = torch::from_blob(const_cast<float*>(obs.data()), {64, 3}, torch::kFloat32);
  const torch::Tensor out = m.forward({in}).toTensor().contiguous();
  ASSERT_EQ(out.numel(), 192);
  for (int i = 0; i < 192; ++i) EXPECT_NEAR(out.data_ptr<float>()[i], expected[static_cast<std::size_t>(i)], 1e-6) << i;
  EXPECT_EQ(m.run_method("std").toTensor().numel(), 3);

  // The same through tandem's loader, and policy.json says what the module is and how it was trained.
  const auto model = PolicyModel::load(tmp / "policy");
  std::vector<float> mean(192);
  model->mean(obs.data(), 64, mean.data());
  for (int i = 0; i < 192; ++i) EXPECT_EQ(mean[static_cast<std::size_t>(i)], out.data_ptr<float>()[i]);
  EXPECT_EQ(model->info().at("format"), "tandem.policy/1");
  EXPECT_EQ(model->info().at("provenance").at("steps"), run.options.steps);
  EXPECT_EQ(model->info().at("action").at("scale_m"), 0.005);
}

TEST(Trainer, SameSeedGivesTheSameWeightsOnAnyExecutor) {
  SmallRun run;
  run.options.steps = 2 * 16 * 32;
  const PegScene s(0.0, run.settings);
  SerialExecutor serial;
  ThreadPoolExecutor pool(2);
  Trainer a(s.scene, run.ppo, run.options, serial), b(s.scene, run.ppo, run.options, pool);
  a.run(CancelToken());
  b.run(CancelToken());
  EXPECT_EQ(a.parameters(), b.parameters());
  run.options.seed = 1;
  Trainer c(s.scene, run.ppo, run.options, pool);
  c.run(CancelToken());
  EXPECT_NE(a.parameters(), c.parameters());
}

TEST(Trainer, ResumedRunEndsWithTheSameWeightsAsAnUninterruptedOne) {
  tandem::test::TempDir tmp;
  SmallRun run;
  // Episodes of 48 actions against epochs of 32: the checkpoint after the second epoch is taken mid-episode, with
  // plugs in contact.
  run.settings.episode_steps = 48;
  run.options.steps = 5 * 16 * 32;
  const PegScene s(0.0, run.settings);
  ThreadPoolExecutor pool(2);
  Trainer whole(s.scene, run.ppo, run.options, pool);
  whole.run(CancelToken());

  run.options.checkpoint = tmp / "checkpoint.pt";
  {
    // Killed after its second epoch: the cancel fires inside the third.
    CancelToken cancel;
    Trainer first(s.scene, run.ppo, run.options, pool);
    const auto kill_after_two = [&](const TrainRecord& r) {
      if (r.steps == 2 * 16 * 32) cancel.cancel();
    };
    EXPECT_THROW(first.run(cancel, kill_after_two), Cancelled);
    ASSERT_TRUE(std::filesystem::exists(run.options.checkpoint));
  }
  Trainer resumed(s.scene, run.ppo, run.options, pool);
  resumed.run(CancelToken());
  EXPECT_EQ(resumed.steps(), whole.steps());
  EXPECT_EQ(resumed.parameters(), whole.parameters());
  ASSERT_EQ(resumed.log().size(), whole.log().size());
  for (std::size_t k = 0; k < whole.log().size(); ++k)
    EXPECT_EQ(resumed.log()[k].success_rate, whole.log()[k].success_rate) << "epoch " << k;

  // Another run's checkpoint is refused with the reason, not silently mixed in.
  run.options.seed = 9;
  Trainer other(s.scene, run.ppo, run.options, pool);
  try {
    other.run(CancelToken());
    ADD_FAILURE() << "a checkpoint of another seed was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another training run"), std::string::npos) << e.what();
  }
}

// A run that trains across sessions: paused at an episode start, its checkpoint holds no contact caches (smaller
// than one taken mid-episode), and the run resumed from it ends with the weights of an uninterrupted one.
TEST(Trainer, PausedAtAnEpisodeStartResumesFromASmallCheckpoint) {
  tandem::test::TempDir tmp;
  SmallRun run;
  run.settings.episode_steps = 64;  // an episode start after every second epoch
  run.options.steps = 6 * 16 * 32;
  const PegScene s(0.0, run.settings);
  ThreadPoolExecutor pool(2);
  Trainer whole(s.scene, run.ppo, run.options, pool);
  whole.run(CancelToken());
  EXPECT_FALSE(whole.paused());

  TrainOptions mid = run.options;  // the same run's checkpoint after its first epoch, mid-episode
  mid.checkpoint = tmp / "mid.pt";
  {
    CancelToken cancel;
    Trainer first(s.scene, run.ppo, mid, pool);
    EXPECT_THROW(first.run(cancel, [&](const TrainRecord&) { cancel.cancel(); }), Cancelled);
  }
  run.options.checkpoint = tmp / "checkpoint.pt";
  run.options.pause_after_seconds = 1e-9;  // pause at the first episode start
  Trainer paused(s.scene, run.ppo, run.options, pool);
  paused.run(CancelToken());
  EXPECT_TRUE(paused.paused());
  EXPECT_EQ(paused.steps(), 2u * 16 * 32);
  EXPECT_LT(std::filesystem::file_size(run.options.checkpoint), std::filesystem::file_size(mid.checkpoint));

  run.options.pause_after_seconds = 0.0;
  Trainer resumed(s.scene, run.ppo, run.options, pool);
  resumed.run(CancelToken());
  EXPECT_FALSE(resumed.paused());
  EXPECT_EQ(resumed.resumed_from(), 2u * 16 * 32);
  EXPECT_EQ(resumed.parameters(), whole.parameters());
  ASSERT_EQ(resumed.log().size(), whole.log().size());
  for (std::size_t k = 0; k < whole.log().size(); ++k)
    EXPECT_EQ(resumed.log()[k].success_rate, whole.log()[k].success_rate) << "epoch " << k;
}

TEST(TrainCli, TrainsOnThePlanOfTheGeneratedPegAndEvaluateRunsThePolicy) {
  tandem::test::TempDir tmp;
  ASSERT_EQ(tandem::test::run_tandem("example peg --out " + (tmp / "peg").string()).code, 0);
  const auto plan = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " +
                                             (tmp / "out").string() + " --stages motion");
  ASSERT_EQ(plan.code, 0) << plan.output;
  const std::string policy = (tmp / "policy").string();
  const auto train = tandem::test::run_tandem("train " + (tmp / "out").string() + " --out " + policy +
                                              " --envs 64 --steps 4096 --seed 3");
  ASSERT_EQ(train.code, 0) << train.output;
  EXPECT_NE(train.output.find("4096 env-steps"), std::string::npos) << train.output;
  for (const char* f : {"policy.pt", "policy.json", "train.log"})
    EXPECT_TRUE(std::filesystem::exists(tmp / "policy" / f)) << f;
  const nlohmann::json info = tandem::test::read_json(tmp / "policy" / "policy.json");
  EXPECT_NE(info.at("provenance").at("command").get<std::string>().find("--seed 3"), std::string::npos);
  EXPECT_EQ(info.at("provenance").at("plans"), nlohmann::json::array({"peg"}));

  const auto eval = tandem::test::run_tandem("evaluate " + (tmp / "out").string() + " --policy " + policy +
                                             " --trials 32");
  ASSERT_EQ(eval.code, 0) << eval.output;
  const nlohmann::json doc = tandem::test::read_json(tmp / "out" / "insertion.json");
  EXPECT_EQ(doc.at("evaluations")[0].at("trials"), 32);

  // A folder that is not a plan, and a policy folder without a policy, are named in the error.
  const auto bad = tandem::test::run_tandem("train " + (tmp / "peg").string() + " --out " + policy + "2");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find((tmp / "peg").string()), std::string::npos) << bad.output;
  const auto missing = tandem::test::run_tandem("evaluate " + (tmp / "out").string() + " --policy " +
                                                (tmp / "peg").string() + " --trials 8");
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.output.find("policy.pt"), std::string::npos) << missing.output;
}

// `tandem train --pause-after`: the run stops at the first episode start past the time (127 epochs: episodes of 127
// actions, epochs of 32) with its checkpoint, its log and the policy so far as snapshot/, and no policy.pt of its own.
TEST(TrainCli, PausedRunLeavesItsCheckpointAndASnapshot) {
  tandem::test::TempDir tmp;
  ASSERT_EQ(tandem::test::run_tandem("example peg --out " + (tmp / "peg").string()).code, 0);
  ASSERT_EQ(tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " + (tmp / "out").string() +
                                     " --stages motion")
                .code,
            0);
  const auto paused = tandem::test::run_tandem("train " + (tmp / "out").string() + " --out " +
                                               (tmp / "policy").string() +
                                               " --envs 16 --steps 200000 --seed 3 --pause-after 0.001");
  ASSERT_EQ(paused.code, 0) << paused.output;
  EXPECT_NE(paused.output.find("paused policy at 65024 of 200192 env-steps"), std::string::npos) << paused.output;
  EXPECT_FALSE(std::filesystem::exists(tmp / "policy" / "policy.pt"));
  EXPECT_TRUE(std::filesystem::exists(tmp / "policy" / "checkpoint.pt"));
  const nlohmann::json info = tandem::test::read_json(tmp / "policy" / "snapshot" / "policy.json");
  EXPECT_EQ(info.at("provenance").at("paused_at_steps"), 65024);
  EXPECT_EQ(info.at("provenance").at("budget_steps"), 200000);
  std::ifstream log(tmp / "policy" / "train.log");
  std::size_t lines = 0;
  for (std::string line; std::getline(log, line);) ++lines;
  EXPECT_EQ(lines, 127u);
  const auto eval = tandem::test::run_tandem("evaluate " + (tmp / "out").string() + " --policy " +
                                             (tmp / "policy" / "snapshot").string() + " --trials 8");
  EXPECT_EQ(eval.code, 0) << eval.output;
}

// The insertion stage of a plan (DESIGN.md pipeline step 7): open loop and the policy on the same socket noise, and
// the policy's files among the artifacts, loadable by libtorch alone; a resumed run writes the same files.
TEST(InsertionStage, RunsThePolicyBesideOpenLoopAndShipsItsFiles) {
  namespace fs = std::filesystem;
  namespace pl = tandem::pipeline;
  tandem::test::TempDir tmp;
  ASSERT_EQ(tandem::test::run_tandem("example peg --out " + (tmp / "peg").string()).code, 0);
  const auto plan = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " +
                                             (tmp / "out").string() + " --stages motion");
  ASSERT_EQ(plan.code, 0) << plan.output;
  const auto train = tandem::test::run_tandem("train " + (tmp / "out").string() + " --out " +
                                              (tmp / "policy").string() + " --envs 64 --steps 4096 --seed 3");
  ASSERT_EQ(train.code, 0) << train.output;

  pl::PlanOptions o;
  o.until = "insertion";
  for (const char* stage : {"precedence", "grasps", "sequence", "fixture", "motion"})
    o.resume[stage] = {tandem::test::read_json(tmp / "out" / (std::string(stage) + ".json")), 0.0};
  pl::InsertionStageOptions stage_options;
  stage_options.policy = (tmp / "policy").string();
  stage_options.trials = 64;
  o.stages.set(stage_options);
  ThreadPoolExecutor executor(2);
  CancelToken cancel;
  NullProgress quiet;
  const pl::PlanResult r = pl::run_plan(tmp / "peg", o, executor, cancel, quiet);
  ASSERT_EQ(r.status, Status::Succeeded) << r.error;
  const nlohmann::json& doc = r.stages.back().document;
  ASSERT_EQ(r.stages.back().name, "insertion");
  ASSERT_EQ(doc.at("evaluations").size(), 2u);
  EXPECT_EQ(doc.at("evaluations")[0].at("policy"), "openloop");
  EXPECT_EQ(doc.at("evaluations")[1].at("policy"), "policy");
  for (const auto& e : doc.at("evaluations")) EXPECT_EQ(e.at("trials"), 64);
  EXPECT_EQ(doc.at("policy").at("name"), "policy");
  pl::write_artifacts(r, tmp / "job");
  // The artifact is the trained policy: the same actions from plain libtorch as from the folder it came from.
  const auto shipped = PolicyModel::load(tmp / "job" / "policy");
  const auto trained = PolicyModel::load(tmp / "policy");
  const std::vector<float> obs{0.001f, -0.002f, -0.01f, 0.0f, 0.0f, -0.02f};
  std::vector<float> a(6), b(6);
  shipped->mean(obs.data(), 2, a.data());
  trained->mean(obs.data(), 2, b.data());
  EXPECT_EQ(a, b);
  torch::jit::Module m = torch::jit::load((tmp / "job" / "policy" / "policy.pt").string());
  EXPECT_EQ(m.forward({torch::zeros({1, 3})}).toTensor().size(1), 3);

  // Resumed from its document, the stage writes the same artifacts.
  pl::PlanOptions again = o;
  again.resume["insertion"] = {doc, 0.0};
  const pl::PlanResult resumed = pl::run_plan(tmp / "peg", again, executor, cancel, quiet);
  ASSERT_EQ(resumed.status, Status::Succeeded) << resumed.error;
  EXPECT_TRUE(resumed.stages.back().resumed);
  pl::write_artifacts(resumed, tmp / "job2");
  for (const char* f : {"policy/policy.pt", "policy/policy.json", "insertion.json"}) {
    std::ifstream x(tmp / "job" / f, std::ios::binary), y(tmp / "job2" / f, std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(x), {}), std::string(std::istreambuf_iterator<char>(y), {}))
        << f;
  }

  // A policy folder that is not one is named; the run fails at that stage.
  stage_options.policy = (tmp / "peg").string();
  o.stages.set(stage_options);
  const pl::PlanResult bad = pl::run_plan(tmp / "peg", o, executor, cancel, quiet);
  EXPECT_EQ(bad.status, Status::Failed);
  EXPECT_NE(bad.error.find("policy.pt"), std::string::npos) << bad.error;

  // Options for stages: a malformed one, an unknown stage and a bad assembly.json section are named.
  const auto shape = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " + (tmp / "x").string() +
                                              " --option insertion");
  EXPECT_EQ(shape.code, 1);
  EXPECT_NE(shape.output.find("expected STAGE.KEY=VALUE"), std::string::npos) << shape.output;
  const auto lunch = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " + (tmp / "x").string() +
                                              " --option lunch.train=1");
  EXPECT_EQ(lunch.code, 1);
  EXPECT_NE(lunch.output.find("unknown stage 'lunch'"), std::string::npos) << lunch.output;
  const auto motion = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " + (tmp / "x").string() +
                                               " --stages load --option motion.range=0.5");
  EXPECT_EQ(motion.code, 1);
  EXPECT_NE(motion.output.find("stage_options.motion: unknown option 'range', expected none"), std::string::npos)
      << motion.output;
  {
    std::ofstream f(tmp / "peg" / "assembly.json");
    f << R"({"unit": "mm", "stage_options": {"insertion": 3}})";
  }
  const auto section = tandem::test::run_tandem("plan " + (tmp / "peg").string() + " --out " + (tmp / "x").string() +
                                                " --stages load");
  EXPECT_EQ(section.code, 1);
  EXPECT_NE(section.output.find("field 'stage_options' must map stage names to objects"), std::string::npos)
      << section.output;
}
