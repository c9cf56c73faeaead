#include "tandem/pipeline/insertion.h"

#include <fstream>
#include <optional>

#include "tandem/learn/policy.h"
#include "tandem/planner/error.h"
#include "tandem/planner/format.h"

namespace tandem::pipeline {

namespace fs = std::filesystem;
using planner::InputError;

sim::InsertionSource insertion_source(const PlanResult& plan, sim::SocketMode socket,
                                      const sim::InsertionSettings& settings) {
  const auto* precedence = plan.get<planner::PrecedenceResult>("precedence");
  const auto* motion = plan.get<planner::MotionResult>("motion");
  if (!precedence || !motion || motion->status != planner::Status::Succeeded)
    throw InputError("insertion: the plan of " + plan.assembly_dir.string() +
                     " has no succeeded motion stage (motion.json) to take its insertions from");
  const planner::Assembly& assembly = *plan.assembly();
  const planner::Workcell& workcell = plan.context->workcell();
  std::string name = fs::path(plan.assembly_dir).filename().string();
  if (name.empty()) name = fs::path(plan.assembly_dir).parent_path().filename().string();
  return {name, &assembly, &workcell, sim::insertion_tasks(assembly, *precedence, *motion, workcell, socket, settings)};
}

namespace {

// The scene of one plan's insertion steps (its distance fields are the slow part of building it).
std::shared_ptr<const sim::InsertionScene> one_plan_scene(sim::InsertionSource source,
                                                          const sim::InsertionSettings& settings,
                                                          planner::Executor& executor, planner::ProgressSink& progress) {
  progress.progress("insertion", 0.0, "building the distance fields");
  return std::make_shared<const sim::InsertionScene>(std::vector<sim::InsertionSource>{std::move(source)}, settings,
                                                     executor);
}

// insertion.json's `policy`: the learned policy's name and the folder its files came from.
nlohmann::json policy_field(const learn::PolicyModel& model, const fs::path& dir) {
  return {{"name", model.info().value("name", dir.filename().string())}, {"dir", fs::absolute(dir).string()}};
}

}  // namespace

nlohmann::json evaluate_plan_insertions(const PlanResult& plan, const InsertionRequest& request,
                                        planner::Executor& executor, const planner::CancelToken& cancel,
                                        planner::ProgressSink& progress) {
  auto scene = one_plan_scene(insertion_source(plan, request.socket, request.settings), request.settings, executor,
                              progress);
  std::unique_ptr<sim::InsertionPolicy> policy;
  nlohmann::json field = nullptr;  // as the insertion stage writes it: the folder a learned policy came from
  if (request.policy == "openloop") {
    policy = std::make_unique<sim::OpenLoopPolicy>();
  } else if (request.policy == "gaussian") {
    policy = std::make_unique<sim::GaussianPolicy>(1.0, request.seed);
  } else {
    auto model = learn::PolicyModel::load(request.policy);
    field = policy_field(*model, request.policy);
    policy = std::make_unique<learn::StochasticPolicy>(std::move(model), request.seed);
  }
  std::vector<sim::InsertionEvaluation> evaluations{
      sim::evaluate_insertion(scene, *policy, request.trials, request.seed, executor, cancel, progress)};
  nlohmann::json doc = sim::insertion_json(*scene, evaluations);
  doc["policy"] = field;
  return doc;
}

namespace {

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot read the file");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A stretch [start, start + share] of the stage's progress bar for a part of its work.
class ScaledProgress final : public planner::ProgressSink {
 public:
  ScaledProgress(planner::ProgressSink& to, double start, double share) : to_(to), start_(start), share_(share) {}
  void progress(const std::string& stage, double fraction, const std::string& message) override {
    to_.progress(stage, start_ + share_ * fraction, message);
  }

 private:
  planner::ProgressSink& to_;
  double start_, share_;
};

// The policy folder's files as the stage's artifacts.
std::vector<File> policy_files(const fs::path& dir) {
  return {{"policy/policy.pt", read_bytes(dir / "policy.pt")}, {"policy/policy.json", read_bytes(dir / "policy.json")}};
}

}  // namespace

namespace {

// The request's options for the stage (stage_options.insertion), checked.
struct RequestedInsertion {
  std::uint64_t train_steps = 0;  // train_insertion: env-steps of a specialist trained for the job; 0: none
  std::size_t envs = 256;
  std::optional<std::size_t> trials;
  double checkpoint_seconds = 60.0;
};

RequestedInsertion requested_insertion(const nlohmann::json& o) {
  RequestedInsertion r;
  const auto count = [&](const char* key, std::uint64_t low) {
    const nlohmann::json& v = o.at(key);
    if (!v.is_number_integer() || v.get<std::int64_t>() < static_cast<std::int64_t>(low))
      throw InputError(std::string("stage_options.insertion.") + key + ": expected an integer >= " +
                       std::to_string(low) + ", got " + v.dump());
    return v.get<std::uint64_t>();
  };
  for (const auto& [key, value] : o.items()) {
    if (key == "train_insertion")
      r.train_steps = count("train_insertion", 0);
    else if (key == "envs")
      r.envs = count("envs", 16);
    else if (key == "trials")
      r.trials = count("trials", 1);
    else if (key == "checkpoint_seconds" && value.is_number() && value.get<double>() >= 0)
      r.checkpoint_seconds = value.get<double>();
    else if (key == "checkpoint_seconds")
      throw InputError("stage_options.insertion.checkpoint_seconds: expected a number >= 0, got " + value.dump());
  }
  return r;
}

}  // namespace

std::vector<std::string> insertion_stage_option_keys() {
  return {"train_insertion", "envs", "trials", "checkpoint_seconds"};
}

InsertionStageResult run_insertion_stage(const Context& c, const planner::CancelToken& cancel,
                                         planner::ProgressSink& progress) {
  const auto& o = c.options<InsertionStageOptions>();
  const RequestedInsertion req = requested_insertion(c.request_options("insertion"));
  const std::size_t trials = req.trials.value_or(o.trials);
  const sim::InsertionSettings settings;
  std::vector<sim::InsertionTask> tasks =
      sim::insertion_tasks(c.assembly(), c.get<planner::PrecedenceResult>("precedence"),
                           c.get<planner::MotionResult>("motion"), c.workcell(), o.socket, settings);
  if (req.train_steps > 0 && c.work_dir().empty())
    throw InputError("stage_options.insertion.train_insertion: this run has no work folder to keep the training's "
                     "checkpoint in");
  InsertionStageResult out;
  nlohmann::json policy = nullptr;
  if (tasks.empty()) {
    out.document = {{"format", "tandem.insertion/1"}, {"tasks", nlohmann::json::array()},
                    {"evaluations", nlohmann::json::array()}, {"policy", nullptr}};
    return out;
  }
  auto scene = one_plan_scene({"plan", &c.assembly(), &c.workcell(), std::move(tasks)}, settings, c.executor(), progress);
  // The policy: a specialist trained for the job when asked, else the one named, else the shipped generalist.
  fs::path dir = o.policy.empty() ? learn::shipped_generalist() : fs::path(o.policy);
  std::string absent;
  const double train_share = req.train_steps > 0 ? 0.8 : 0.0;  // of the stage's progress bar
  std::uint64_t resumed_from = 0;
  if (req.train_steps > 0) {
    dir = c.work_dir() / "insertion" / "policy";
    learn::PpoSettings ppo;
    ppo.envs = req.envs;
    learn::TrainOptions train;
    train.steps = req.train_steps;
    train.seed = c.seed();
    train.checkpoint = c.work_dir() / "insertion" / "checkpoint.pt";
    train.checkpoint_seconds = req.checkpoint_seconds;  // what a killed daemon loses at most
    learn::Trainer trainer(scene, ppo, train, c.executor());
    trainer.run(cancel, [&](const learn::TrainRecord& r) {
      progress.progress("insertion", train_share * static_cast<double>(r.steps) / static_cast<double>(train.steps),
                        planner::format("training a specialist: %llu of %llu env-steps, success %.1f %%",
                                        static_cast<unsigned long long>(r.steps),
                                        static_cast<unsigned long long>(train.steps), 100 * r.success_rate));
    });
    resumed_from = trainer.resumed_from();
    trainer.save_policy(dir, {{"name", "specialist"},
                              {"command", planner::format("stage_options.insertion.train_insertion=%llu envs=%zu",
                                                          static_cast<unsigned long long>(req.train_steps), req.envs)},
                              {"seed", c.seed()},
                              {"socket", sim::to_string(o.socket)},
                              {"plans", {"plan"}}});
  } else if (o.policy.empty() && !fs::exists(dir / "policy.pt")) {
    absent = "no generalist is shipped yet (" + (dir / "policy.pt").string() + " is absent): open loop only";
  }
  std::shared_ptr<const learn::PolicyModel> model;
  if (absent.empty()) {
    model = learn::PolicyModel::load(dir);
    policy = policy_field(*model, dir);
    policy["trained_for_job"] = req.train_steps > 0;
    if (req.train_steps > 0) policy["resumed_from_steps"] = resumed_from;
  }
  // Both evaluations draw the same socket noise from the job's seed: the rates compare policies, not luck.
  ScaledProgress eval_progress(progress, train_share, model ? 0.5 * (1 - train_share) : 1 - train_share);
  std::vector<sim::InsertionEvaluation> evaluations;
  sim::OpenLoopPolicy open_loop;
  evaluations.push_back(sim::evaluate_insertion(scene, open_loop, trials, c.seed(), c.executor(), cancel, eval_progress));
  if (model) {
    learn::StochasticPolicy learned(model, c.seed());
    ScaledProgress second(progress, train_share + 0.5 * (1 - train_share), 0.5 * (1 - train_share));
    evaluations.push_back(sim::evaluate_insertion(scene, learned, trials, c.seed(), c.executor(), cancel, second));
  }
  out.document = sim::insertion_json(*scene, evaluations);
  out.document["policy"] = policy;
  if (!absent.empty()) out.document["policy_absent"] = absent;
  if (model) out.files = policy_files(dir);
  return out;
}

InsertionStageResult insertion_stage_from_json(const nlohmann::json& d) {
  if (!d.is_object() || d.value("format", "") != "tandem.insertion/1" || !d.contains("evaluations"))
    throw InputError("insertion.json: expected a tandem.insertion/1 document with 'evaluations'");
  InsertionStageResult out;
  out.document = d;
  // A document without `policy` (tandem evaluate before the stage existed) ran no policy whose files to ship.
  if (d.contains("policy") && !d.at("policy").is_null())
    out.files = policy_files(d.at("policy").at("dir").get<std::string>());
  return out;
}

Summary insertion_stage_summary(const nlohmann::json& d) {
  Summary s;
  const std::size_t steps = d.at("tasks").size();
  if (steps == 0) {
    s.text = "insertion: the plan has no insertion steps\n";
    return s;
  }
  for (const auto& e : d.at("evaluations")) {
    const std::string name = e.at("policy").get<std::string>();
    s.text += planner::format("insertion, %s: %.1f %% of %zu trials over %zu steps (95 %% interval %.1f-%.1f %%)\n",
                              name.c_str(), 100 * e.at("rate").get<double>(), e.at("trials").get<std::size_t>(),
                              steps, 100 * e.at("interval").at(0).get<double>(),
                              100 * e.at("interval").at(1).get<double>());
    s.fields["rates"][name] = e.at("rate");
  }
  if (d.contains("policy_absent")) s.text += "insertion: " + d.at("policy_absent").get<std::string>() + "\n";
  return s;
}

namespace {

std::string train_log_line(const learn::TrainRecord& r) {
  return planner::format("steps %llu episodes %llu success %.4f reward %.3f actor %.5f critic %.5f entropy %.4f "
                         "sigma %.4f seconds %.1f\n",
                         static_cast<unsigned long long>(r.steps), static_cast<unsigned long long>(r.episodes),
                         r.success_rate, r.mean_reward, r.actor_loss, r.critic_loss, r.entropy, r.sigma, r.seconds);
}

// The log as the trainer holds it (resumed runs included, once each): the lines appended after the last checkpoint
// of a killed run are replaced by the ones the resumed run trained again.
void write_train_log(const fs::path& file, const std::vector<learn::TrainRecord>& records) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    for (const auto& r : records) out << train_log_line(r);
    if (!out) throw InputError(file.string() + ": cannot write the training log");
  }
  fs::rename(tmp, file);
}

}  // namespace

std::vector<learn::TrainRecord> train_insertion_policy(const TrainRequest& request, planner::Executor& executor,
                                                       const planner::CancelToken& cancel,
                                                       const std::function<void(const learn::TrainRecord&)>& on_epoch) {
  if (request.plans.empty()) throw InputError("train: name at least one plan folder");
  if (request.out.empty()) throw InputError("train: --out names the policy folder");
  std::vector<PlanResult> plans;
  std::vector<sim::InsertionSource> sources;
  const sim::InsertionSettings settings;
  for (const fs::path& dir : request.plans) {
    plans.push_back(read_plan(dir, {}, executor));
    if (!plans.back().context) throw InputError(dir.string() + ": " + plans.back().error);
  }
  for (const PlanResult& p : plans) sources.push_back(insertion_source(p, request.socket, settings));
  auto scene = std::make_shared<const sim::InsertionScene>(sources, settings, executor);
  learn::TrainOptions options = request.train;
  if (options.checkpoint.empty()) options.checkpoint = request.out / "checkpoint.pt";
  learn::Trainer trainer(scene, request.ppo, options, executor);
  fs::create_directories(request.out);
  std::ofstream log(request.out / "train.log", std::ios::app);
  trainer.run(cancel, [&](const learn::TrainRecord& r) {
    log << train_log_line(r);
    log.flush();
    if (on_epoch) on_epoch(r);
  });
  log.close();
  write_train_log(request.out / "train.log", trainer.log());
  nlohmann::json plan_names = nlohmann::json::array();
  for (const auto& s : sources) plan_names.push_back(s.name);
  nlohmann::json provenance = {{"name", request.name.empty() ? request.out.filename().string() : request.name},
                               {"command", request.command},
                               {"seed", options.seed},
                               {"socket", sim::to_string(request.socket)},
                               {"plans", plan_names}};
  if (trainer.paused()) {
    // The policy as far as it has trained, to evaluate the run's progress; the folder's own policy.pt comes only
    // with the whole budget.
    provenance["paused_at_steps"] = trainer.steps();
    provenance["budget_steps"] = options.steps;
    trainer.save_policy(request.out / "snapshot", provenance);
    return trainer.log();
  }
  trainer.save_policy(request.out, provenance);
  return trainer.log();
}

}  // namespace tandem::pipeline
