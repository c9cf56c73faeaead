// The grasp stage: candidates and feasibility per part (in chunks, so two workers share a part's work), then
// subsampling, hold-vs-motion sets and pair filtering per part pair. Every random choice comes from a seed derived
// from (job seed, part id, candidate id), so the result does not depend on the worker count.
#include <algorithm>
#include <map>
#include <numeric>
#include <set>

#include "stage.h"
#include "tandem/planner/grasps.h"
#include "tandem/planner/random.h"

namespace tandem::planner {
namespace {

using grasps::Candidate;
using grasps::Scene;

constexpr std::size_t kChunk = 24;  // candidates per task: small enough to balance two workers on few parts

// Items [begin, end) of list `list`: one parallel task.
struct Chunk {
  std::size_t list, begin, end;
};
// Every list cut into chunks of at most kChunk items, in list order.
std::vector<Chunk> chunked(const std::vector<std::size_t>& sizes) {
  std::vector<Chunk> chunks;
  for (std::size_t k = 0; k < sizes.size(); ++k)
    for (std::size_t b = 0; b < sizes[k]; b += kChunk) chunks.push_back({k, b, std::min(b + kChunk, sizes[k])});
  return chunks;
}

std::uint64_t mix(std::uint64_t a, std::uint64_t b) { return SplitMix(a ^ (b * 0x9E3779B97F4A7C15ull)).next(); }

// Grasps of one collision signature kept before the rest of the sample is drawn.
constexpr std::size_t kPerSignature = 2;

// A deterministic sample of at most k grasps, kept in their original (id) order. The reference samples uniformly
// (SPEC 3.6); that can drop every grasp of a rare collision signature (the parts a grasp needs gone, or blocks),
// and with them every sequence: on the car, 2 of ~330 chassis hold grasps leave the body's motion free, and a
// uniform 100 often keeps neither. So every signature first keeps up to kPerSignature grasps (random ones), and the
// remaining slots are drawn uniformly from the rest. Signatures are sets of part ids; grasps of one signature are
// interchangeable for feasibility and differ only in their pairs and scores.
template <class Signature>
std::vector<Grasp> subsample(std::vector<Grasp> all, std::size_t k, std::uint64_t seed, Signature signature) {
  if (all.size() <= k) return all;
  std::vector<std::size_t> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  SplitMix rng(seed);
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  std::vector<char> kept(all.size(), 0);
  std::map<decltype(signature(all[0])), std::size_t> per;
  std::size_t count = 0;
  for (std::size_t i : order)
    if (count < k && per[signature(all[i])]++ < kPerSignature) kept[i] = 1, ++count;
  for (std::size_t i : order)
    if (count < k && !kept[i]) kept[i] = 1, ++count;
  std::vector<Grasp> out;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (kept[i]) out.push_back(std::move(all[i]));
  return out;
}

Scene make_scene(const Assembly& assembly, const PrecedenceResult& precedence, const Workcell& workcell,
                 const GraspOptions& options) {
  Scene s;
  s.workcell = &workcell;
  s.options = options;
  s.centre = workcell.assembly_centre;
  s.ground_top = workcell.table_z + workcell.ground_safety;
  s.keepout = workcell.fixture_keepout();
  for (const PartMotion& m : precedence.parts) {
    grasps::ScenePart sp;
    sp.part = assembly.find(m.id);
    sp.box = sp.part->stats.aabb;
    sp.box.min += s.centre;
    sp.box.max += s.centre;
    sp.movable = m.direction.has_value();
    if (!m.direction || m.path.empty() || options.timesteps < 2) {
      sp.timesteps = {Eigen::Vector3d::Zero()};
    } else {
      // linspace(0, N − 1, timesteps) over the recorded path samples (SPEC 3.5). The reference truncates; rounding
      // picks the nearer sample, and for the precedence stage's 5 samples and 3 timesteps both give 0, 2, 4.
      const std::size_t last = m.path.size() - 1;
      for (int t = 0; t < options.timesteps; ++t)
        sp.timesteps.push_back(
            m.path[static_cast<std::size_t>(std::lround(static_cast<double>(t) * last / (options.timesteps - 1)))]);
    }
    s.parts.push_back(std::move(sp));
  }
  for (std::size_t i = 0; i < s.parts.size(); ++i) {
    const auto after = parts_after(precedence, precedence.parts[i].id);
    for (const PartMotion& m : precedence.parts)
      s.parts[i].after.push_back(std::find(after.begin(), after.end(), m.id) != after.end());
  }
  for (ArmRole role : {ArmRole::Move, ArmRole::Hold})
    s.arms[static_cast<int>(role)] = grasps::arm_bodies(workcell.arm(role), workcell.buffers);
  return s;
}

/// What the sampling batches found: every feasible move and hold grasp per part, before subsampling.
struct Feasible {
  std::vector<std::vector<Grasp>> move, hold;
};

/// Candidates and their feasibility. Batches: every part once, then again (fresh pairs) for the parts still lacking
/// a move or a hold grasp. Batch membership depends only on earlier batches' results, so it is the same for any
/// worker count. Fills the parts' candidate counts and rejection tallies in `result`.
Feasible sample_and_check(const Scene& scene, const std::vector<std::uint64_t>& seeds, GraspResult& result,
                          grasps::Tally& tally, Executor& executor, const CancelToken& cancel, ProgressSink& progress) {
  const std::size_t n = scene.parts.size();
  const GraspOptions& options = scene.options;
  Feasible found{std::vector<std::vector<Grasp>>(n), std::vector<std::vector<Grasp>>(n)};
  std::vector<std::size_t> todo(n);
  std::iota(todo.begin(), todo.end(), 0);
  for (int batch = 0; batch <= options.extra_batches && !todo.empty(); ++batch) {
    progress.progress("grasps", 0.5 * batch / (options.extra_batches + 1),
                      "sampling antipodal pairs on " + std::to_string(todo.size()) + " parts");
    std::vector<grasps::CandidateSet> sets(todo.size());
    executor.parallel_for(todo.size(), [&](std::size_t k) {
      cancel.throw_if_cancelled();
      const std::size_t i = todo[k];
      sets[k] = grasps::make_candidates(scene, static_cast<int>(i), mix(seeds[i], 0x62000 + batch),
                                        static_cast<int>(result.parts[i].candidates));
    });

    // Feasibility in chunks of candidates; a chunk's checker owns its IK solvers.
    std::vector<std::size_t> sizes;
    for (const auto& set : sets) sizes.push_back(set.candidates.size());
    const std::vector<Chunk> chunks = chunked(sizes);
    std::vector<std::vector<grasps::Outcome>> outcomes(chunks.size());
    std::vector<grasps::Tally> tallies(chunks.size());
    executor.parallel_for(chunks.size(), [&](std::size_t k) {
      const Chunk& c = chunks[k];
      const std::size_t i = todo[c.list];
      grasps::Checker checker(scene, static_cast<int>(i));
      for (std::size_t j = c.begin; j < c.end; ++j) {
        cancel.throw_if_cancelled();
        const Candidate& cand = sets[c.list].candidates[j];
        outcomes[k].push_back(checker.check(cand, mix(seeds[i], static_cast<std::uint64_t>(cand.id) + 1)));
      }
      tallies[k] = checker.tally;
    });
    for (const auto& t : tallies) tally.add(t);
    for (std::size_t k = 0; k < todo.size(); ++k) {
      PartGrasps& p = result.parts[todo[k]];
      p.pairs += sets[k].pairs;
      p.candidates += sets[k].generated;
      for (const auto& [why, count] : sets[k].rejected) {
        p.rejected_move[why] += count;
        p.rejected_hold[why] += count;
      }
    }
    for (std::size_t k = 0; k < chunks.size(); ++k)
      for (auto& o : outcomes[k]) {
        const std::size_t i = todo[chunks[k].list];
        if (o.move)
          found.move[i].push_back(std::move(*o.move));
        else
          ++result.parts[i].rejected_move[o.move_reason];
        if (o.hold)
          found.hold[i].push_back(std::move(*o.hold));
        else
          ++result.parts[i].rejected_hold[o.hold_reason];
      }
    std::vector<std::size_t> next;
    for (std::size_t i : todo)
      if (found.move[i].empty() || found.hold[i].empty()) next.push_back(i);
    todo = std::move(next);
  }
  return found;
}

/// Records which motions each feasible hold grasp blocks (SPEC 3.5 "hold vs other parts' motions") and keeps a
/// seeded sample of each part's feasible grasps (SPEC 3.6, every collision signature represented).
void keep_sample(const Scene& scene, const std::vector<std::uint64_t>& seeds, Feasible& found, GraspResult& result,
                 grasps::Tally& tally, Executor& executor, const CancelToken& cancel) {
  const std::size_t n = scene.parts.size();
  // The motion conflicts are part of a hold grasp's signature, so they are found before sampling; in chunks of
  // grasps rather than one task per part, which left one worker idle behind the part with most hold grasps.
  std::vector<std::size_t> sizes;
  for (const auto& hold : found.hold) sizes.push_back(hold.size());
  const std::vector<Chunk> chunks = chunked(sizes);
  std::vector<grasps::Tally> chunk_tallies(chunks.size());
  executor.parallel_for(chunks.size(), [&](std::size_t k) {
    cancel.throw_if_cancelled();
    const Chunk& c = chunks[k];
    grasps::Checker checker(scene, static_cast<int>(c.list));
    for (std::size_t j = c.begin; j < c.end; ++j) checker.add_motion_conflicts(found.hold[c.list][j]);
    chunk_tallies[k] = checker.tally;
  });
  for (const auto& t : chunk_tallies) tally.add(t);
  executor.parallel_for(n, [&](std::size_t i) {
    cancel.throw_if_cancelled();
    PartGrasps& p = result.parts[i];
    p.feasible_move = found.move[i].size();
    p.feasible_hold = found.hold[i].size();
    p.move = subsample(std::move(found.move[i]), scene.options.max_grasps, mix(seeds[i], 0x6d6f7665),
                       [](const Grasp& g) { return g.collide_move; });
    p.hold = subsample(std::move(found.hold[i]), scene.options.max_grasps, mix(seeds[i], 0x686f6c64),
                       [](const Grasp& g) { return std::make_pair(g.hold_fix, g.hold_move); });
  });
}

/// The stage's status: every part graspable, and every part in at least one usable pair (SPEC 3.8's success rule).
void judge(GraspResult& result);

std::string dominant(const PartGrasps& p) {
  std::map<std::string, std::uint64_t> all = p.rejected_move;
  for (const auto& [k, v] : p.rejected_hold) all[k] += v;
  std::string best = "no candidate";
  std::uint64_t most = 0;
  for (const auto& [k, v] : all)
    if (v > most) best = k, most = v;
  return best;
}

}  // namespace

std::vector<std::string> parts_after(const PrecedenceResult& precedence, const std::string& id) {
  std::set<std::string> seen;
  std::vector<std::string> stack{id};
  while (!stack.empty()) {
    const std::string cur = stack.back();
    stack.pop_back();
    for (const auto& e : precedence.edges)
      if (e.after == cur && seen.insert(e.before).second) stack.push_back(e.before);
  }
  seen.erase(id);
  return {seen.begin(), seen.end()};
}

GraspResult plan_grasps(const Assembly& assembly, const PrecedenceResult& precedence, const Workcell& workcell,
                        const GraspOptions& options, Executor& executor, const CancelToken& cancel,
                        ProgressSink& progress) {
  const Scene scene = make_scene(assembly, precedence, workcell, options);
  const std::size_t n = scene.parts.size();
  GraspResult result;
  result.workcell = workcell.name;
  std::vector<std::uint64_t> seeds(n);
  for (std::size_t i = 0; i < n; ++i) seeds[i] = mix(options.seed, stable_hash(precedence.parts[i].id));
  result.parts.resize(n);
  for (std::size_t i = 0; i < n; ++i) result.parts[i].id = precedence.parts[i].id;

  grasps::Tally tally;
  Feasible found = sample_and_check(scene, seeds, result, tally, executor, cancel, progress);
  for (const PartGrasps& p : result.parts) result.counters.candidates += p.candidates;
  progress.progress("grasps", 0.6, "subsampling and hold-vs-motion sets");
  keep_sample(scene, seeds, found, result, tally, executor, cancel);
  progress.progress("grasps", 0.7, "filtering dual-arm pairs");
  result.pairs = grasps::filter_pairs(scene, result.parts, executor, cancel, tally, result.counters.pair_checks);
  result.counters.ik_calls = tally.ik_calls;
  result.counters.collision_queries = tally.collision_queries;
  judge(result);
  if (result.status == Status::Succeeded) progress.progress("grasps", 1.0, "done");
  return result;
}

namespace {

void judge(GraspResult& result) {
  for (const PartGrasps& p : result.parts)
    if (p.move.empty() && p.hold.empty()) {
      result.status = Status::Infeasible;
      result.message = "part " + p.id + " has no feasible grasp (dominant rejection: " + dominant(p) + ")";
      return;
    }
  if (result.parts.size() < 2) return;
  for (const PartGrasps& p : result.parts) {
    const bool used = std::any_of(result.pairs.begin(), result.pairs.end(), [&](const GraspPairs& g) {
      return !g.ids.empty() && (g.move_part == p.id || g.hold_part == p.id);
    });
    if (!used) {
      result.status = Status::Infeasible;
      result.message = "part " + p.id + " is in no usable grasp pair (" + std::to_string(p.move.size()) + " move, " +
                       std::to_string(p.hold.size()) + " hold grasps; arms or grippers collide)";
      return;
    }
  }
}

}  // namespace

}  // namespace tandem::planner
