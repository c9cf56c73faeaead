#include "policy_file.h"

#include <torch/script.h>

#include <fstream>

#include "tandem/planner/error.h"
#include "tandem/planner/format.h"

namespace tandem::learn::detail {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json values(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kFloat64).contiguous();
  return json(std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel()));
}

}  // namespace

json policy_json(const sim::InsertionScene& scene, const std::vector<int>& hidden, const PolicyWeights& w,
                 double obs_clip) {
  const sim::InsertionSettings& s = scene.settings();
  json tasks = json::array();
  for (std::size_t k = 0; k < scene.tasks().size(); ++k)
    tasks.push_back({{"assembly", scene.source_of(k)}, {"plug", scene.tasks()[k].plug},
                     {"socket", scene.tasks()[k].socket}});
  return {
      {"format", "tandem.policy/1"},
      {"observation",
       {{"size", 3},
        {"definition", "T(g - p): g the planned assembled position of the plug's centroid, p where it is now (world, m)"},
        {"frame", "T(d) = S R d: R the smallest rotation taking the insertion direction onto -z (a half turn about an "
                  "axis perpendicular to z for an insertion along +z), S = diag(1, 1, 1/s), s = path length / "
                  + planner::format("%g", s.path_length) + " m"}}},
      {"action",
       {{"size", 3},
        {"clip", {-1.0, 1.0}},
        {"pipeline", "a clamped to [-1, 1]; delta = scale (R^T diag(1, 1, s) a + r / |S R r|), r = g - p (world); "
                     "the impedance target is the measured fingertip (grasp centre) + delta, or with PLAI the last "
                     "target + delta with its lead clipped per path-frame axis"},
        {"scale_m", s.action_scale},
        {"sampling", "N(forward(obs), std()) per action, as the reference evaluates; the mean for a deterministic "
                     "run"}}},
      {"controller",
       {{"period_s", s.action_period},
        {"stiffness_n_per_m", s.stiffness},
        {"damping_n_s_per_m", s.damping},
        {"rot_stiffness_nm_per_rad", s.rot_stiffness},
        {"rot_damping_nm_s_per_rad", s.rot_damping},
        {"point", "the grasp centre (fingertip centre); orientation target held at the start"},
        {"episode_steps", s.episode_steps}}},
      {"network",
       {{"hidden", hidden},
        {"activation", "elu"},
        {"log_std", values(w.log_std)},
        {"torchscript", "policy.pt: forward(obs[n, 3]) -> action mean [n, 3] (observation normaliser inside); "
                        "std() -> sigma [3]"}}},
      {"normaliser", {{"mean", values(w.obs_mean)}, {"var", values(w.obs_var)}, {"clip", obs_clip}}},
      {"trained_on", tasks}};
}

json success_curve(const std::vector<TrainRecord>& log) {
  json curve = json::array();
  const std::size_t span = std::max<std::size_t>(1, (log.size() + 199) / 200);
  for (std::size_t k = 0; k < log.size(); k += span) {
    std::uint64_t episodes = 0;
    double successes = 0;
    for (std::size_t j = k; j < std::min(log.size(), k + span); ++j) {
      episodes += log[j].episodes;
      successes += log[j].success_rate * static_cast<double>(log[j].episodes);
    }
    const std::size_t last = std::min(log.size(), k + span) - 1;
    if (episodes) curve.push_back({log[last].steps, successes / static_cast<double>(episodes)});
  }
  return curve;
}

void write_policy(const fs::path& dir, const PolicyWeights& w, const json& info) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw planner::InputError(dir.string() + ": cannot create the policy folder (" + ec.message() + ")");
  torch::jit::Module m("TandemInsertionPolicy");
  m.register_buffer("obs_mean", w.obs_mean.to(torch::kFloat32).contiguous());
  m.register_buffer("obs_var", w.obs_var.to(torch::kFloat32).contiguous());
  m.register_parameter("log_std", w.log_std.to(torch::kFloat32).contiguous(), false);
  std::string src = "def forward(self, obs):\n";
  src += planner::format("    x = torch.clamp((obs - self.obs_mean) / torch.sqrt(self.obs_var + 1e-5), %.17g, %.17g)\n",
                         -w.obs_clip, w.obs_clip);
  for (std::size_t k = 0; k < w.weights.size(); ++k) {
    m.register_parameter("w" + std::to_string(k), w.weights[k].to(torch::kFloat32).contiguous(), false);
    m.register_parameter("b" + std::to_string(k), w.biases[k].to(torch::kFloat32).contiguous(), false);
    const std::string layer = planner::format("torch.addmm(self.b%zu, x, self.w%zu.t())", k, k);
    src += k + 1 < w.weights.size() ? "    x = torch.elu(" + layer + ")\n" : "    return " + layer + "\n";
  }
  src += "def std(self):\n    return torch.exp(self.log_std)\n";
  m.define(src);
  const fs::path pt = dir / "policy.pt", js = dir / "policy.json";
  m.save((pt.string() + ".tmp"));
  fs::rename(pt.string() + ".tmp", pt);
  {
    std::ofstream out(js.string() + ".tmp");
    out << info.dump(2) << "\n";
    if (!out.flush()) throw planner::InputError(js.string() + ": cannot write the file");
  }
  fs::rename(js.string() + ".tmp", js);
}

}  // namespace tandem::learn::detail
