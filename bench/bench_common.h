#pragma once
// What every benchmark program shares: its command line, the shared-assets check, the median.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "tandem/planner/paths.h"

namespace tandem::bench {

/// `--repeat N --workers K` of a benchmark program.
struct Args {
  int repeat;
  std::size_t workers;
};

inline Args parse_args(int argc, char** argv, Args defaults) {
  Args a = defaults;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat")) a.repeat = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--workers")) a.workers = std::strtoul(argv[++i], nullptr, 10);
  }
  return a;
}

/// The shared Fabrica assemblies folder, or empty after printing why (the caller then exits 77: skipped).
inline std::filesystem::path fabrica_root(const char* program) {
  const auto root = planner::assets_dir() / "fabrica";
  if (std::filesystem::exists(root)) return root;
  std::fprintf(stderr, "%s: %s is absent (set TANDEM_ASSETS)\n", program, root.c_str());
  return {};
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace tandem::bench
