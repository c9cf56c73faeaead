// The insertion environment per shared Fabrica assembly (Panda workcell): scene build time and memory, env-steps per
// second of 1024 environments on the worker pool, and Table 3's open-loop row (1024 trials per assembly) in both
// socket modes beside the paper's. The upstream stages (precedence to motion) run once through the pipeline and
// are not timed.
// Usage: build/bin/bench_insertion [--workers K] [--only ASSEMBLY] [--cache DIR] [--trials N] [--envs N]
//        [--trace TASK] [--task TASK] [--friction MU] [--random] [--plans NAME=DIR,...]
//        (--trace prints one open-loop episode of that task, action by action, instead of the tables; --task times
//        the environments on that task alone; --random times actions drawn from N(0, 1), as an untrained policy
//        explores, instead of open loop.)
#include <sys/resource.h>

#include <chrono>
#include <iostream>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_common.h"
#include "tandem/planner/format.h"
#include "tandem/sim/insertion.h"

using namespace tandem::planner;
using namespace tandem::sim;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

struct Paper {
  const char* name;
  double open_loop;
};
const Paper kPaper[] = {{"beam", 21.48}, {"plumbers_block", 24.22}, {"car", 2.34}, {"gamepad", 2.34},
                        {"cooling_manifold", 3.91}};

void trace(const std::shared_ptr<const InsertionScene>& scene, std::size_t task, Executor& executor) {
  InsertionEnv env(scene, 1, 0, task);
  env.reset(executor);
  const InsertionTask& t = scene->tasks()[task];
  std::printf("task %zu: plug %s, path %.2f mm, scale %.3f, offset %s mm\n", task, t.plug.c_str(),
              1000 * (t.frame.goal - t.frame.start).norm(), t.frame.scale,
              format("%.2f %.2f %.2f", 1000 * env.socket_offset(0).x(), 1000 * env.socket_offset(0).y(),
                     1000 * env.socket_offset(0).z())
                  .c_str());
  {
    Eigen::SelfAdjointEigenSolver<Matrix6d> es(t.inertia);
    std::printf("inertia eigenvalues %s\n", format("%.4g %.4g %.4g %.4g %.4g %.4g", es.eigenvalues()[0], es.eigenvalues()[1], es.eigenvalues()[2], es.eigenvalues()[3], es.eigenvalues()[4], es.eigenvalues()[5]).c_str());
    std::cout << t.inertia << "\n";
  }
  for (const StaticShape& sh : scene->shapes(task)) {
    std::printf("shape tag %d (%s):\n", sh.tag, scene->socket_parts()[sh.tag].c_str());
    for (double z = 0.03; z > -0.005; z -= 0.0025) {
      const Eigen::Vector3d p = t.plug_goal * t.reference;
      const Eigen::Vector3d local = sh.pose.inverse() * Eigen::Vector3d(p.x(), p.y(), z);
      const SdfSample q = sh.field->query(local);
      std::printf("   local (%.1f %.1f %.1f) mm: %.3f mm fine %d lb %.3f\n", 1000 * local.x(), 1000 * local.y(), 1000 * local.z(), 1000 * q.distance, q.fine, 1000 * sh.field->lower_bound(local));
    }
  }
  for (int k = 0; k < scene->settings().episode_steps; ++k) {
    const InsertionBatch& b = env.step(nullptr, executor);
    const Eigen::Vector3d p = env.plug_pose(0) * t.reference;
    const Eigen::Vector3d o = t.frame.to_frame(t.frame.goal - p);
    std::printf("%3d obs %7.2f %7.2f %7.2f mm  reward %8.2f  world to goal %6.2f mm%s\n", k, 1000 * o.x(),
                1000 * o.y(), 1000 * o.z(), b.reward[0], 1000 * (t.frame.goal - p).norm(),
                b.done[0] ? (b.success[0] ? "  done: success" : "  done: failure") : "");
    std::size_t touching = 0, plug_points = 0;
    double deepest = 0;
    std::string tags;
    for (const Contact& c : env.contacts(0)) {
      if (c.impulse <= 0) continue;
      ++touching;
      deepest = std::min(deepest, c.distance);
      plug_points += c.point_index < static_cast<int>(scene->body(task).surface.points.size()) ? 1 : 0;
      const Eigen::Vector3d b = scene->body(task).surface.points[static_cast<std::size_t>(c.point_index)];
      const Eigen::Vector3d l = t.socket_pose.inverse() * (c.point - env.socket_offset(0));
      tags += format(" %d:d%.3f@body(%.1f,%.1f,%.1f)local(%.1f,%.1f,%.1f)n(%.2f,%.2f,%.2f)", c.tag, 1000 * c.distance, 1000 * b.x(), 1000 * b.y(), 1000 * b.z(), 1000*l.x(), 1000*l.y(), 1000*l.z(), c.normal.x(), c.normal.y(), c.normal.z());
    }
    if (touching) std::printf("      %zu contacts pushing, deepest %.3f mm:%s\n", touching, 1000 * deepest, tags.substr(0, 400).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {1, 2});
  (void)repeat;
  std::string only, cache;
  std::size_t trials = 1024, envs = 1024;
  long trace_task = -1, only_task = -1;
  bool random_actions = false;
  std::string plans;
  double friction = InsertionSettings{}.contact.friction;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--cache")) cache = argv[i + 1];
    if (!std::strcmp(argv[i], "--trials")) trials = std::strtoul(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--envs")) envs = std::strtoul(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--trace")) trace_task = std::atol(argv[i + 1]);
    if (!std::strcmp(argv[i], "--task")) only_task = std::atol(argv[i + 1]);
    if (!std::strcmp(argv[i], "--friction")) friction = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--plans")) plans = argv[i + 1];
  }
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--random")) random_actions = true;
  // The rows: plan folders NAME=DIR given, else the five shared assemblies planned through motion.
  struct Row {
    std::string name;
    double paper = -1;
    std::filesystem::path plan;
  };
  std::vector<Row> rows;
  for (std::size_t at = 0; at < plans.size();) {
    const std::size_t end = std::min(plans.find(',', at), plans.size());
    const std::string item = plans.substr(at, end - at);
    const std::size_t eq = item.find('=');
    rows.push_back({item.substr(0, eq), -1, item.substr(eq + 1)});
    at = end + 1;
  }
  const auto root = rows.empty() ? tandem::bench::fabrica_root(argv[0]) : std::filesystem::path("-");
  if (root.empty()) return 77;
  if (rows.empty())
    for (const Paper& paper : kPaper) rows.push_back({paper.name, paper.open_loop, {}});
  ThreadPoolExecutor executor(workers);
  InsertionSettings settings;
  settings.contact.friction = friction;
  std::printf("command: %s --workers %zu%s%s --trials %zu --envs %zu --friction %g (%zu threads)\n\n", argv[0],
              workers, cache.empty() ? "" : " --cache ", cache.c_str(), trials, envs, friction,
              executor.concurrency());
  if (trace_task < 0)
    std::printf(
        "| assembly | steps | scene s | scene MB | env-steps/s (%zu envs) | peak RSS MB | open loop %% (subassembly) "
        "| open loop %% (predecessor) | paper %% |\n|---|---|---|---|---|---|---|---|---|\n",
        envs);
  for (const Row& paper : rows) {
    if (!only.empty() && only != paper.name) continue;
    tandem::pipeline::PlanResult plan;
    try {
      if (paper.plan.empty()) {
        plan = tandem::bench::cached_upstream(root / paper.name, "motion", "panda", cache,
                                              {"precedence", "grasps", "sequence", "fixture", "motion"}, executor);
      } else {
        plan = tandem::pipeline::read_plan(paper.plan, {}, executor);
        if (!plan.get<MotionResult>("motion")) throw std::runtime_error(plan.error);
      }
    } catch (const std::exception& e) {
      std::printf("| %s | upstream failed: %s |\n", paper.name.c_str(), std::string(e.what()).substr(0, 160).c_str());
      continue;
    }
    const Assembly& a = *plan.assembly();
    const Workcell& w = plan.context->workcell();
    const auto& precedence = *plan.get<PrecedenceResult>("precedence");
    const auto& motion = *plan.get<MotionResult>("motion");
    double rate[2] = {0, 0};
    double scene_s = 0, scene_mb = 0, steps_per_s = 0;
    std::size_t steps = 0;
    for (SocketMode mode : {SocketMode::Subassembly, SocketMode::Predecessor}) {
      auto t0 = std::chrono::steady_clock::now();
      auto scene = std::make_shared<const InsertionScene>(
          a, w, insertion_tasks(a, precedence, motion, w, mode, settings), settings, executor);
      if (trace_task >= 0) {
        trace(scene, static_cast<std::size_t>(trace_task), executor);
        break;
      }
      if (mode == SocketMode::Subassembly) {
        scene_s = since(t0);
        steps = scene->tasks().size();
        // Throughput: the median of three open-loop episodes of `envs` environments after a first one (which fills
        // the distance fields' fine blocks near the contacts; a training run pays that once).
        std::vector<InsertionTask> one;
        if (only_task >= 0) one.push_back(scene->tasks().at(static_cast<std::size_t>(only_task)));
        const auto timed = only_task < 0 ? scene
                                         : std::make_shared<const InsertionScene>(a, w, one, settings, executor);
        InsertionEnv env(timed, envs, 1);
        env.reset(executor);
        // Open loop, or (--random) actions drawn from N(0, 1) as an untrained policy explores.
        std::vector<float> noise(3 * envs);
        GaussianPolicy explore(1.0, 11);
        auto act = [&]() -> const float* {
          if (!random_actions) return nullptr;
          explore.act(nullptr, envs, noise.data());
          return noise.data();
        };
        for (int k = 0; k < settings.episode_steps; ++k) env.step(act(), executor);
        std::vector<double> rates;
        for (int episode = 0; episode < 3; ++episode) {
          const std::uint64_t before = env.env_steps();
          t0 = std::chrono::steady_clock::now();
          for (int k = 0; k < settings.episode_steps; ++k) env.step(act(), executor);
          rates.push_back((env.env_steps() - before) / since(t0));
        }
        steps_per_s = tandem::bench::median(rates);
        std::fprintf(stderr, "%s: %.0f points tested per env-step\n", paper.name.c_str(),
                     static_cast<double>(env.points_tested()) / env.env_steps());
        scene_mb = scene->memory_bytes() / 1e6;
      }
      CancelToken cancel;
      NullProgress quiet;
      OpenLoopPolicy open_loop;
      rate[mode == SocketMode::Subassembly ? 0 : 1] =
          100 * evaluate_insertion(scene, open_loop, trials, 0, executor, cancel, quiet).rate();
    }
    if (trace_task >= 0) continue;
    std::printf("| %s | %zu | %.2f | %.0f | %.0f | %.0f | %.2f | %.2f | %s |\n", paper.name.c_str(), steps, scene_s,
                scene_mb, steps_per_s, peak_rss_mb(), rate[0], rate[1],
                paper.paper < 0 ? "—" : format("%.2f", paper.paper).c_str());
    std::fflush(stdout);
  }
  return 0;
}
