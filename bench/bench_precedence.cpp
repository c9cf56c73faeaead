// Precedence planning time per shared Fabrica assembly, beside the paper's Table 1 "Prec" column.
// Usage: build/bin/bench_precedence [--repeat N] [--workers K]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tandem/planner/assembly.h"
#include "bench_common.h"
#include "tandem/planner/precedence.h"

using namespace tandem::planner;

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {3, 2});
  const auto root = tandem::bench::fabrica_root(argv[0]);
  if (root.empty()) return 77;
  ThreadPoolExecutor executor(workers);
  std::printf("command: %s --repeat %d --workers %zu (%zu threads)\n\n", argv[0], repeat, workers,
              executor.concurrency());
  std::printf("| assembly | parts | tiers | edges | base | collision queries | rays | seconds (median of %d) | "
              "paper Prec s (12×6 processes) |\n",
              repeat);
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const std::pair<const char*, double> rows[] = {
      {"beam", 19.7}, {"car", 23.4}, {"cooling_manifold", 20.9}, {"gamepad", 22.2}, {"plumbers_block", 21.6}};
  for (const auto& [name, paper] : rows) {
    CancelToken cancel;
    const Assembly a = load_assembly(root / name, {}, executor, cancel);
    std::vector<double> seconds;
    PrecedenceResult r;
    for (int k = 0; k < repeat; ++k) {
      NullProgress progress;
      const auto t0 = std::chrono::steady_clock::now();
      r = plan_precedence(a, {}, executor, cancel, progress);
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf("| %s | %zu | %zu | %zu | %s | %llu | %llu | %.2f | %.1f |\n", name, a.parts.size(), r.tiers.size(),
                r.edges.size(), r.base_part ? r.base_part->c_str() : "none",
                static_cast<unsigned long long>(r.counters.collision_queries),
                static_cast<unsigned long long>(r.counters.rays), tandem::bench::median(seconds), paper);
  }
  return 0;
}
