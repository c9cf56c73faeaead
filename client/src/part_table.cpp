#include "part_table.h"

#include <cstdio>
#include <string>

namespace tandem::client {

void print_part_table(const nlohmann::json& report) {
  std::printf("%-12s %9s %12s %10s %26s\n", "part", "triangles", "volume cm³", "area cm²", "size x y z (mm)");
  std::size_t triangles = 0;
  for (const auto& p : report.at("parts")) {
    const auto& lo = p.at("bbox_min");
    const auto& hi = p.at("bbox_max");
    triangles += p.at("triangles").get<std::size_t>();
    std::printf("%-12s %9zu %12.3f %10.2f %8.2f %8.2f %8.2f\n", p.at("id").get<std::string>().c_str(),
                p.at("triangles").get<std::size_t>(), p.at("volume_m3").get<double>() * 1e6,
                p.at("area_m2").get<double>() * 1e4, (hi[0].get<double>() - lo[0].get<double>()) * 1e3,
                (hi[1].get<double>() - lo[1].get<double>()) * 1e3, (hi[2].get<double>() - lo[2].get<double>()) * 1e3);
  }
  const auto& in = report.at("input");
  std::printf("%zu parts, %zu triangles, unit %s (%s)\n", report.at("parts").size(), triangles,
              in.value("unit", "?").c_str(), in.value("unit_source", "?").c_str());
}

void print_plan(const nlohmann::json& sequence) {
  if (sequence.value("status", "") != "succeeded") return;
  const auto& steps = sequence.at("steps");
  if (steps.empty()) return;
  std::printf("plan (assembly order): place %s first, held by the hold arm\n",
              steps.front().at("hold_part").get<std::string>().c_str());
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const auto& s = steps[k];
    std::string then;  // the hold arm regrasps between this step and the next
    if (k + 1 < steps.size() && (steps[k + 1].at("hold_part") != s.at("hold_part") ||
                                 steps[k + 1].at("hold_grasp") != s.at("hold_grasp")))
      then = "; then the hold arm regrasps " + steps[k + 1].at("hold_part").get<std::string>();
    std::printf("  %2zu. insert %s (move grasp %d) holding %s (hold grasp %d)%s%s\n", k + 1,
                s.at("move_part").get<std::string>().c_str(), s.at("move_grasp").get<int>(),
                s.at("hold_part").get<std::string>().c_str(), s.at("hold_grasp").get<int>(),
                s.at("stable").get<bool>() ? ", supportive" : "", then.c_str());
  }
  const auto& o = sequence.at("objective");
  std::printf("objective: f1 %d supportive holds, f2 %d hold grasps taken, f3 %.3f cm, f4 %.1f\n", o.at("f1").get<int>(),
              o.at("f2").get<int>(), o.at("f3").get<double>(), o.at("f4").get<double>());
}

}  // namespace tandem::client
