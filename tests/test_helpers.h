#pragma once
// Small helpers shared by the tests: temporary folders, file writing, the shared-assets location.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/mesh.h"
#include "tandem/planner/paths.h"

namespace tandem::test {

/// A fresh folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("tandem-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// The file's bytes ("" when it cannot be opened).
inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The JSON document in `file` (throws nlohmann::json::parse_error when it is not one).
inline nlohmann::json read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

inline void write_text(const std::filesystem::path& file, const std::string& text) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

/// Writes a mesh as OBJ with coordinates multiplied by `scale` (metres → file unit).
inline void write_obj(const std::filesystem::path& file, const planner::TriMesh& m, double scale = 1.0) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  out.precision(12);
  for (const auto& v : m.vertices) out << "v " << v.x() * scale << ' ' << v.y() * scale << ' ' << v.z() * scale << '\n';
  for (const auto& f : m.faces) out << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
}

/// The InputError message of loading `path` (one thread); fails the test when loading succeeds.
inline std::string load_error(const std::filesystem::path& path, const planner::LoadOptions& options = {}) {
  planner::SerialExecutor executor;
  planner::CancelToken cancel;
  try {
    planner::load_assembly(path, options, executor, cancel);
  } catch (const planner::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loading " << path << " succeeded, expected an error";
  return {};
}

/// Exit code and combined stdout + stderr of one run of the `tandem` binary.
struct CliRun {
  int code;
  std::string output;
};

/// Runs build/bin/<binary> (default the `tandem` CLI) with `args` (needs TANDEM_BIN_DIR, set for every test target),
/// killed after `timeout_s` seconds (coreutils timeout; exit code 124) so a stuck command cannot hang CI.
inline CliRun run_tandem(const std::string& args, int timeout_s = 600, const std::string& binary = "tandem") {
  const std::string cmd = "timeout " + std::to_string(timeout_s) + " " + std::string(TANDEM_BIN_DIR) + "/" + binary +
                          " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// The shared assets folder, or empty when it is absent (tests then GTEST_SKIP with the reason).
inline std::filesystem::path shared_assets(const std::string& sub) {
  const auto p = planner::assets_dir() / sub;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

}  // namespace tandem::test

/// Skips the current test, saying which shared asset (a path under the assets folder) is missing.
#define TANDEM_SKIP_WITHOUT_ASSET(sub)                                                    \
  if (::tandem::test::shared_assets(sub).empty())                                         \
  GTEST_SKIP() << "shared asset " << (::tandem::planner::assets_dir() / (sub)).string() \
               << " is absent (set TANDEM_ASSETS to the folder holding fabrica/, panda/, ...)"

/// The same, keeping the asset's path in `var` for the test.
#define TANDEM_REQUIRE_ASSET(var, sub)                                    \
  const std::filesystem::path var = ::tandem::test::shared_assets(sub); \
  TANDEM_SKIP_WITHOUT_ASSET(sub)
