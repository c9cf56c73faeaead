// Intake (issue #16): STEP load + tessellation time of a generated 10-part assembly for several deflections, and
// repair time per broken mesh of the repair tests. Target: under 2 s each on 2 cores.
// Usage: build/bin/bench_intake [--repeat N] [--workers K]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_common.h"
#include "broken_meshes.h"
#include "step_builder.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/geometry/repair.h"
#include "tandem/planner/clock.h"

using namespace tandem::planner;
namespace fs = std::filesystem;

namespace {

struct Peg {
  double x, y, radius, height;
};

/// A 200 x 120 x 20 mm plate with nine round blind holes (0.2 mm clearance) and the nine pegs standing in them:
/// 10 parts, curved surfaces of radii 3 to 11 mm.
std::vector<Peg> write_plate(const fs::path& file) {
  std::vector<Peg> pegs;
  for (int i = 0; i < 9; ++i) pegs.push_back({-70.0 + 70.0 * (i % 3), -35.0 + 35.0 * (i / 3), 3.0 + i, 30.0 + 2 * i});
  tandem::test::StepAssembly s;
  const int plate = s.box("plate", {-100, -60, 0}, {100, 60, 20});
  for (const auto& p : pegs) s.cut_cylinder(plate, {p.x, p.y, 5}, p.radius + 0.2, 16);
  s.place(plate);
  for (std::size_t i = 0; i < pegs.size(); ++i)
    s.place(s.cylinder("peg" + std::to_string(i), {pegs[i].x, pegs[i].y, 5}, pegs[i].radius, pegs[i].height));
  s.write(file);
  return pegs;
}

}  // namespace

int main(int argc, char** argv) {
  const auto [repeat, workers] = tandem::bench::parse_args(argc, argv, {5, 0});
  ThreadPoolExecutor executor(workers);
  std::printf("command: %s --repeat %d --workers %zu (%zu threads)\n\n", argv[0], repeat, workers,
              executor.concurrency());

  const fs::path dir = fs::temp_directory_path() / ("tandem-bench-intake-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto pegs = write_plate(dir / "plate.step");
  std::printf(
      "STEP: 10-part plate with nine round pegs (%s, %ju bytes), load = read + tessellate + validate + "
      "interpenetration\n\n",
      "plate.step", static_cast<std::uintmax_t>(fs::file_size(dir / "plate.step")));
  std::printf(
      "| linear deflection mm | angular rad | triangles | max chord deviation mm | worst peg volume error %% | "
      "read+tessellate+validate s | interpenetration s | load s (median of %d) | max s |\n",
      repeat);
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [lin, ang] :
       std::vector<std::pair<double, double>>{{0.5, 0.5}, {0.1, 0.5}, {0.05, 0.5}, {0.05, 0.2}, {0.01, 0.2}}) {
    LoadOptions opt;
    opt.step = {lin * 1e-3, ang};
    std::vector<double> total, read, pen;
    std::size_t tris = 0;
    double worst = 0, deviation = 0;
    for (int r = 0; r < repeat; ++r) {
      CancelToken cancel;
      const auto t0 = std::chrono::steady_clock::now();
      const Assembly a = load_assembly(dir / "plate.step", opt, executor, cancel);
      total.push_back(seconds_since(t0));
      read.push_back(a.timings.at(0).second);
      pen.push_back(a.timings.at(1).second);
      tris = a.triangle_count();
      worst = deviation = 0;
      for (std::size_t i = 0; i < pegs.size(); ++i) {
        const Peg& g = pegs[i];
        const Part& part = *a.find("peg" + std::to_string(i));
        const double exact = M_PI * g.radius * g.radius * g.height * 1e-9;
        worst = std::max(worst, std::abs(part.stats.volume - exact) / exact);
        // Vertices lie on the cylinder; the farthest the facets get from it is at the middle of an edge.
        for (const auto& f : part.mesh.faces)
          for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3d m = 0.5e3 * (part.mesh.vertices[f[k]] + part.mesh.vertices[f[(k + 1) % 3]]);
            const double rho = std::hypot(m.x() - g.x, m.y() - g.y);
            const double off =
                std::min({std::abs(g.radius - rho), std::abs(m.z() - 5), std::abs(m.z() - 5 - g.height)});
            deviation = std::max(deviation, off);
          }
      }
    }
    std::printf("| %.2f | %.1f | %zu | %.4f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", lin, ang, tris, deviation,
                100 * worst, tandem::bench::median(read), tandem::bench::median(pen), tandem::bench::median(total),
                *std::max_element(total.begin(), total.end()));
  }

  std::printf("\nRepair (repair_mesh, default options) per broken mesh of the repair tests\n\n");
  std::printf("| mesh | triangles in | triangles out | what was repaired | repair s (median of %d) | max s |\n",
              repeat);
  std::printf("|---|---|---|---|---|---|\n");
  const std::vector<std::pair<std::string, TriMesh>> broken{
      {"cube with a missing face", tandem::test::open_cube(0.01)},
      {"two overlapping cubes", tandem::test::overlapping_cubes()},
      {"duplicated faces + T-junction seams", tandem::test::seamed_cube()},
      {"gear: hub + 24 teeth, each overlapping the hub", tandem::test::toothed_wheel(24)},
      {"gear: hub + 100 teeth, each overlapping the hub", tandem::test::toothed_wheel(100)},
      {"gear: hub + 300 teeth, each overlapping the hub", tandem::test::toothed_wheel(300)},
  };
  for (const auto& [name, mesh] : broken) {
    std::vector<double> times;
    RepairOutcome out;
    for (int r = 0; r < repeat; ++r) {
      out = repair_mesh(mesh, {});
      times.push_back(out.report.seconds);
    }
    std::printf("| %s | %zu | %zu | %s | %.3f | %.3f |\n", name.c_str(), mesh.faces.size(), out.mesh.faces.size(),
                out.remaining.empty() ? out.report.summary().c_str() : ("refused: " + out.remaining).c_str(),
                tandem::bench::median(times), *std::max_element(times.begin(), times.end()));
  }
  fs::remove_all(dir);
  return 0;
}
