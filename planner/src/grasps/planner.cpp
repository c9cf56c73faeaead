// The grasp stage: candidates and feasibility per part (in chunks, so two workers share a part's work), then
// subsampling, hold-vs-motion sets and pair filtering per part pair. Every random choice comes from a seed derived
// from (job seed, part id, candidate id), so the result does not depend on the worker count.
#include <algorithm>
#include <numeric>
#include <set>

#include "../precedence/random.h"
#include "stage.h"
#include "tandem/planner/grasps.h"

namespace tandem::planner {
namespace {

using grasps::Candidate;
using grasps::Scene;
using precedence::SplitMix;
using precedence::stable_hash;

constexpr std::size_t kChunk = 24;  // candidates per task: small enough to balance two workers on few parts

std::uint64_t mix(std::uint64_t a, std::uint64_t b) { return SplitMix(a ^ (b * 0x9E3779B97F4A7C15ull)).next(); }

// A deterministic sample of at most k items, kept in their original (id) order.
std::vector<Grasp> subsample(std::vector<Grasp> all, std::size_t k, std::uint64_t seed) {
  if (all.size() <= k) return all;
  std::vector<std::size_t> idx(all.size());
  std::iota(idx.begin(), idx.end(), 0);
  SplitMix rng(seed);
  for (std::size_t i = 0; i < k; ++i) std::swap(idx[i], idx[i + rng.below(idx.size() - i)]);
  idx.resize(k);
  std::sort(idx.begin(), idx.end());
  std::vector<Grasp> out;
  for (std::size_t i : idx) out.push_back(std::move(all[i]));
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
    if (!m.direction || m.path.empty() || options.timesteps < 2) {
      sp.timesteps = {Eigen::Vector3d::Zero()};
    } else {
      // linspace(0, N − 1, timesteps) over the recorded path samples (SPEC 3.5), rounded like the reference.
      const std::size_t last = m.path.size() - 1;
      for (int t = 0; t < options.timesteps; ++t)
        sp.timesteps.push_back(m.path[static_cast<std::size_t>(
            std::lround(static_cast<double>(t) * last / (options.timesteps - 1)))]);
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
  std::vector<std::vector<Grasp>> all_move(n), all_hold(n);
  grasps::Tally tally;
  // Batches: every part once, then again (fresh pairs) for the parts still lacking a move or a hold grasp. Batch
  // membership depends only on earlier batches' results, so it is the same for any worker count.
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
    struct Chunk {
      std::size_t set, begin, end;
    };
    std::vector<Chunk> chunks;
    for (std::size_t k = 0; k < todo.size(); ++k)
      for (std::size_t b = 0; b < sets[k].candidates.size(); b += kChunk)
        chunks.push_back({k, b, std::min(b + kChunk, sets[k].candidates.size())});
    std::vector<std::vector<grasps::Outcome>> outcomes(chunks.size());
    std::vector<grasps::Tally> tallies(chunks.size());
    executor.parallel_for(chunks.size(), [&](std::size_t k) {
      const Chunk& c = chunks[k];
      const std::size_t i = todo[c.set];
      grasps::Checker checker(scene, static_cast<int>(i));
      for (std::size_t j = c.begin; j < c.end; ++j) {
        cancel.throw_if_cancelled();
        const Candidate& cand = sets[c.set].candidates[j];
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
        const std::size_t i = todo[chunks[k].set];
        if (o.move) all_move[i].push_back(std::move(*o.move));
        else ++result.parts[i].rejected_move[o.move_reason];
        if (o.hold) all_hold[i].push_back(std::move(*o.hold));
        else ++result.parts[i].rejected_hold[o.hold_reason];
      }
    std::vector<std::size_t> next;
    for (std::size_t i : todo)
      if (all_move[i].empty() || all_hold[i].empty()) next.push_back(i);
    todo = std::move(next);
  }
  for (const PartGrasps& p : result.parts) result.counters.candidates += p.candidates;

  progress.progress("grasps", 0.6, "subsampling and hold-vs-motion sets");
  std::vector<grasps::Tally> part_tallies(n);
  executor.parallel_for(n, [&](std::size_t i) {
    cancel.throw_if_cancelled();
    PartGrasps& p = result.parts[i];
    p.feasible_move = all_move[i].size();
    p.feasible_hold = all_hold[i].size();
    p.move = subsample(std::move(all_move[i]), options.max_grasps, mix(seeds[i], 0x6d6f7665));
    p.hold = subsample(std::move(all_hold[i]), options.max_grasps, mix(seeds[i], 0x686f6c64));
    grasps::Checker checker(scene, static_cast<int>(i));
    for (Grasp& g : p.hold) checker.add_motion_conflicts(g);
    part_tallies[i] = checker.tally;
  });
  for (const auto& t : part_tallies) tally.add(t);

  // Pairs for every (move part, hold part) that can occur: pm ≠ ph and pm not removed after ph.
  progress.progress("grasps", 0.7, "filtering dual-arm pairs");
  std::vector<std::vector<std::vector<grasps::Rig>>> mrigs(n), hrigs(n);
  executor.parallel_for(n, [&](std::size_t i) {
    for (const Grasp& g : result.parts[i].move) mrigs[i].push_back(grasps::grasp_rigs(scene, ArmRole::Move, g));
    for (const Grasp& g : result.parts[i].hold) hrigs[i].push_back(grasps::grasp_rigs(scene, ArmRole::Hold, g));
  });
  std::vector<std::pair<std::size_t, std::size_t>> part_pairs;
  for (std::size_t m = 0; m < n; ++m)
    for (std::size_t h = 0; h < n; ++h)
      if (m != h && !scene.parts[h].after[m]) part_pairs.emplace_back(m, h);
  result.pairs.resize(part_pairs.size());
  std::vector<grasps::Tally> pair_tallies(part_pairs.size());
  std::vector<std::uint64_t> pair_checks(part_pairs.size(), 0);
  executor.parallel_for(part_pairs.size(), [&](std::size_t k) {
    const auto [m, h] = part_pairs[k];
    GraspPairs& out = result.pairs[k];
    out.move_part = result.parts[m].id;
    out.hold_part = result.parts[h].id;
    const auto& moves = result.parts[m].move;
    const auto& holds = result.parts[h].hold;
    for (std::size_t a = 0; a < moves.size(); ++a) {
      cancel.throw_if_cancelled();
      const auto& cm = moves[a].collide_move;
      if (std::binary_search(cm.begin(), cm.end(), out.hold_part)) continue;
      for (std::size_t b = 0; b < holds.size(); ++b) {
        const auto& hm = holds[b].hold_move;
        if (std::binary_search(hm.begin(), hm.end(), out.move_part)) continue;
        ++pair_checks[k];
        bool ok = true;
        for (const auto& rig : mrigs[m][a])
          if (!(ok = grasps::rigs_apart(rig, hrigs[h][b].front(), pair_tallies[k]))) break;
        if (ok) out.ids.emplace_back(moves[a].id, holds[b].id);
      }
    }
  });
  for (std::size_t k = 0; k < part_pairs.size(); ++k) {
    tally.add(pair_tallies[k]);
    result.counters.pair_checks += pair_checks[k];
  }
  result.counters.ik_calls = tally.ik_calls;
  result.counters.collision_queries = tally.collision_queries;

  // Status: every part graspable, and every part in at least one usable pair (SPEC 3.8's success rule).
  for (const PartGrasps& p : result.parts)
    if (p.move.empty() && p.hold.empty()) {
      result.status = "infeasible";
      result.message = "part " + p.id + " has no feasible grasp (dominant rejection: " + dominant(p) + ")";
      return result;
    }
  if (n > 1)
    for (const PartGrasps& p : result.parts) {
      const bool used = std::any_of(result.pairs.begin(), result.pairs.end(), [&](const GraspPairs& g) {
        return !g.ids.empty() && (g.move_part == p.id || g.hold_part == p.id);
      });
      if (!used) {
        result.status = "infeasible";
        result.message = "part " + p.id + " is in no usable grasp pair (" + std::to_string(p.move.size()) +
                         " move, " + std::to_string(p.hold.size()) + " hold grasps; arms or grippers collide)";
        return result;
      }
    }
  progress.progress("grasps", 1.0, "done");
  return result;
}

}  // namespace tandem::planner
