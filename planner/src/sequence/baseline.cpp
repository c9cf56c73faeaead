// Path counts and the random baseline of the paper's Table 2: sequences drawn uniformly among the complete
// part-level sequences (move part, hold part per step) that have a complete grasp assignment, each with a grasp
// assignment drawn uniformly among that sequence's complete grasp paths; the baseline is the mean objective.
//
// Counts are doubles: exact while below 2^53, and within rounding of uniform beyond (a 7-part assembly with 100
// grasps per part can have ~10^24 grasp paths, past any integer type).
#include <random>

#include "model.h"

namespace tandem::planner::sequence {
namespace {

// Index drawn with probability weight / total; the uniform double comes from the engine's raw 64-bit output (the
// standard distributions are implementation-defined, so they would make the baseline platform-dependent).
std::size_t pick(const std::vector<double>& weights, std::mt19937_64& engine) {
  double total = 0.0;
  for (double w : weights) total += w;
  const double target = static_cast<double>(engine() >> 11) * 0x1.0p-53 * total;
  double sum = 0.0;
  std::size_t last = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (weights[i] <= 0.0) continue;
    sum += weights[i];
    last = i;
    if (sum > target) return i;
  }
  return last;  // rounding left target at the very top
}

// Sum of `count[i]` over the set bits of row & alive.
double masked_sum(const std::uint64_t* row, const std::vector<std::uint64_t>& alive, const std::vector<double>& count) {
  double s = 0.0;
  for (std::size_t w = 0; w < alive.size(); ++w)
    for (std::uint64_t x = row[w] & alive[w]; x; x &= x - 1) s += count[w * 64 + __builtin_ctzll(x)];
  return s;
}

}  // namespace

void random_baseline(const Problem& pr, const Graph& g, const SequenceOptions& options, const CancelToken& cancel,
                     SequenceResult& result) {
  const int steps = pr.n - 1;
  if (static_cast<int>(g.hold_layers.size()) <= steps) return;
  const auto [lb, le] = g.hold_layers[steps];
  if (lb == le) return;

  // Completion counts per grasp node, backward over the layers. Every stored node is reachable, so the edges out
  // of a node are exactly the pair-table bits restricted to the next state's reachable grasps.
  std::vector<std::vector<double>> hold_count(g.holds.size()), move_count(g.moves.size());
  std::vector<double> hold_parts(g.holds.size(), 0.0), move_parts(g.moves.size(), 0.0);
  std::vector<std::vector<double>> hold_link(g.holds.size()), move_link(g.moves.size());  // part count if live
  for (int h = lb; h < le; ++h) {
    hold_count[h].assign(g.holds[h].value.size(), 0.0);
    for_each_bit(g.holds[h].alive.data(), static_cast<int>(g.holds[h].alive.size()),
                 [&](int d) { hold_count[h][d] = 1.0; });
    hold_parts[h] = 1.0;
  }
  for (int layer = steps; layer >= 1; --layer) {
    cancel.throw_if_cancelled();
    const auto [mb, me] = g.move_layers[layer];
    for (int m = mb; m < me; ++m) {
      const MoveState& ms = g.moves[m];
      move_count[m].assign(ms.best_in.size(), 0.0);
      for (int h : ms.next) {
        const PairTable* t = pr.pair(ms.part, g.holds[h].part);
        double through = 0.0;
        for_each_bit(ms.alive.data(), static_cast<int>(ms.alive.size()), [&](int c) {
          const double s = masked_sum(t->by_move.row(c), g.holds[h].alive, hold_count[h]);
          move_count[m][c] += s;
          through += s;
        });
        move_link[m].push_back(through > 0.0 ? hold_parts[h] : 0.0);
        move_parts[m] += move_link[m].back();
      }
    }
    const auto [hb, he] = g.hold_layers[layer - 1];
    for (int h = hb; h < he; ++h) {
      const HoldState& hs = g.holds[h];
      hold_count[h].assign(hs.value.size(), 0.0);
      for (int m : hs.next) {
        const MoveState& ms = g.moves[m];
        double through = 0.0;
        if (hs.part < 0) {
          for_each_bit(ms.alive.data(), static_cast<int>(ms.alive.size()), [&](int c) { through += move_count[m][c]; });
          hold_count[h][0] += through;
        } else {
          // hold_fix of a reachable hold grasp is already clear of these parts (a subset of its own state's).
          const PairTable* t = pr.pair(ms.part, hs.part);
          for_each_bit(hs.alive.data(), static_cast<int>(hs.alive.size()), [&](int b) {
            const double s = masked_sum(t->by_hold.row(b), ms.alive, move_count[m]);
            hold_count[h][b] += s;
            through += s;
          });
        }
        hold_link[h].push_back(through > 0.0 ? move_parts[m] : 0.0);
        hold_parts[h] += hold_link[h].back();
      }
    }
  }
  result.counters.part_sequences = hold_parts[0];
  result.counters.grasp_sequences = hold_count[0][0];
  if (options.random_samples == 0 || hold_count[0][0] <= 0.0) return;

  std::mt19937_64 engine(options.seed);
  BaselineObjective base;
  Score sum;
  while (base.samples < options.random_samples && base.draws < options.baseline_max_draws) {
    cancel.throw_if_cancelled();
    ++base.draws;
    // A part-level sequence, uniformly: each live link weighted by the sequences it completes.
    std::vector<int> ms_path, hs_path{0};
    while (static_cast<int>(ms_path.size()) < steps) {
      const int h = hs_path.back();
      const int m = g.holds[h].next[pick(hold_link[h], engine)];
      ms_path.push_back(m);
      hs_path.push_back(g.moves[m].next[pick(move_link[m], engine)]);
    }
    // Grasp paths along it, counted backward; a sequence whose links only meet on other sequences is redrawn.
    std::vector<std::vector<double>> hc(steps + 1), mc(steps + 1);
    hc[steps].assign(g.holds[hs_path[steps]].value.size(), 0.0);
    for_each_bit(g.holds[hs_path[steps]].alive.data(), static_cast<int>(g.holds[hs_path[steps]].alive.size()),
                 [&](int d) { hc[steps][d] = 1.0; });
    for (int k = steps; k >= 1; --k) {
      const MoveState& ms = g.moves[ms_path[k - 1]];
      const HoldState &hs = g.holds[hs_path[k]], &prev = g.holds[hs_path[k - 1]];
      const PairTable* t = pr.pair(ms.part, hs.part);
      mc[k].assign(ms.best_in.size(), 0.0);
      for_each_bit(ms.alive.data(), static_cast<int>(ms.alive.size()),
                   [&](int c) { mc[k][c] = masked_sum(t->by_move.row(c), hs.alive, hc[k]); });
      hc[k - 1].assign(prev.value.size(), 0.0);
      if (prev.part < 0) {
        for (double x : mc[k]) hc[k - 1][0] += x;
      } else {
        const PairTable* tp = pr.pair(ms.part, prev.part);
        for_each_bit(prev.alive.data(), static_cast<int>(prev.alive.size()),
                     [&](int b) { hc[k - 1][b] = masked_sum(tp->by_hold.row(b), ms.alive, mc[k]); });
      }
    }
    if (hc[0][0] <= 0.0) continue;
    // A grasp path, uniformly among this sequence's: each choice weighted by the paths it completes.
    Score o;
    int b = 0;
    for (int k = 1; k <= steps; ++k) {
      const MoveState& ms = g.moves[ms_path[k - 1]];
      const HoldState &hs = g.holds[hs_path[k]], &prev = g.holds[hs_path[k - 1]];
      std::vector<double> w(mc[k].size(), 0.0);
      for (std::size_t c = 0; c < w.size(); ++c)
        if (prev.part < 0 || pr.pair(ms.part, prev.part)->by_hold.test(b, static_cast<int>(c))) w[c] = mc[k][c];
      const int c = static_cast<int>(pick(w, engine));
      const PairTable* t = pr.pair(ms.part, hs.part);
      std::vector<double> v(hc[k].size(), 0.0);
      for (std::size_t d = 0; d < v.size(); ++d)
        if (t->by_move.test(c, static_cast<int>(d))) v[d] = hc[k][d];
      const int d = static_cast<int>(pick(v, engine));
      const bool switched = prev.part != hs.part || b != d;
      o = plus(o, pr.stable(ms.remaining | bit(ms.part), ms.part, hs.part), switched, pr.parts[ms.part].move[c].f3,
               pr.f4(ms.part, hs.part, c, d));
      b = d;
    }
    result.baseline_samples.push_back(to_objective(o));
    ++base.samples;
    sum.f1 += o.f1;
    sum.f2 += o.f2;
    sum.f3 += o.f3;
    sum.f4 += o.f4;
  }
  if (base.samples) {
    // Exact sums divided (floored) once: samples all equal to the optimum give exactly its value, so the mean can
    // never beat it through rounding.
    const double s = static_cast<double>(base.samples);
    base.f1 = sum.f1 / s;
    base.f2 = sum.f2 / s;
    base.f3_m = to_double(sum.f3 / static_cast<Fixed>(base.samples));
    base.f4 = to_double(sum.f4 / static_cast<Fixed>(base.samples));
  }
  result.random_baseline = base;
}

}  // namespace tandem::planner::sequence
