#pragma once
// Internals of the sequence stage shared by its translation units: the compiled problem (part bitmasks, grasp pair
// bit matrices, per-grasp scores) and the layered grasp-level DAG that the search builds and the DP scores.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tandem/planner/sequence.h"

namespace tandem::planner::sequence {

/// A set of parts as bits of their index in Problem::parts (at most 63 parts).
using Mask = std::uint64_t;
inline Mask bit(int i) { return Mask{1} << i; }

/// Exact fixed-point value in units of 2^-64 (metres for f3, rad × contacts for f4). The objective sums f3 and f4
/// over steps; in floating point those sums depend on the order of the terms, so two orders of the same steps
/// (common with symmetric parts) would differ by an ulp and that noise, not f4, would decide between them, and a DP
/// could lose the optimum when rounding merges prefixes. Fixed-point sums are exact and order-independent; every
/// per-step value ≥ 2^-11 is represented without change.
using Fixed = __int128;
inline Fixed to_fixed(double x) { return static_cast<Fixed>(std::nearbyint(x * 0x1p64)); }
inline double to_double(Fixed v) { return static_cast<double>(v) * 0x1p-64; }

/// The objective as the DP accumulates it (f3, f4 exact).
struct Score {
  int f1 = 0, f2 = 0;
  Fixed f3 = 0, f4 = 0;
};
/// Strict lexicographic order (f1 max, f2 min, f3 min, f4 max).
inline bool better(const Score& a, const Score& b) {
  if (a.f1 != b.f1) return a.f1 > b.f1;
  if (a.f2 != b.f2) return a.f2 < b.f2;
  if (a.f3 != b.f3) return a.f3 < b.f3;
  return a.f4 > b.f4;
}
inline Score plus(Score s, bool stable, bool switched, Fixed f3, Fixed f4) {
  s.f1 += stable;
  s.f2 += switched;
  s.f3 += f3;
  s.f4 += f4;
  return s;
}
inline Objective to_objective(const Score& s) { return {s.f1, s.f2, to_double(s.f3), to_double(s.f4)}; }

/// 64-bit words needed for `n` bits (at least one, so empty sets still have storage).
inline int words_for(std::size_t n) { return n == 0 ? 1 : static_cast<int>((n + 63) / 64); }

/// Calls f(index) for every set bit of a `words`-word bit set, in increasing order.
template <class F>
void for_each_bit(const std::uint64_t* w, int words, F&& f) {
  for (int i = 0; i < words; ++i)
    for (std::uint64_t x = w[i]; x; x &= x - 1) f(i * 64 + __builtin_ctzll(x));
}

inline int popcount(const std::uint64_t* w, int words) {
  int n = 0;
  for (int i = 0; i < words; ++i) n += __builtin_popcountll(w[i]);
  return n;
}

inline bool test_bit(const std::vector<std::uint64_t>& w, int i) { return (w[i >> 6] >> (i & 63)) & 1u; }
inline void set_bit(std::vector<std::uint64_t>& w, int i) { w[i >> 6] |= std::uint64_t{1} << (i & 63); }

/// Row-major bit matrix: `rows` rows of `cols` bits, each row `words` 64-bit words.
struct BitMatrix {
  int rows = 0, cols = 0, words = 1;
  std::vector<std::uint64_t> data;
  BitMatrix() = default;
  BitMatrix(int r, int c) : rows(r), cols(c), words(words_for(c)), data(static_cast<std::size_t>(r) * words, 0) {}
  const std::uint64_t* row(int r) const { return data.data() + static_cast<std::size_t>(r) * words; }
  void set(int r, int c) { data[static_cast<std::size_t>(r) * words + (c >> 6)] |= std::uint64_t{1} << (c & 63); }
  bool test(int r, int c) const { return (row(r)[c >> 6] >> (c & 63)) & 1u; }
};

/// A move grasp as the search needs it: id, the parts that must be gone, its torque score f3 (metres).
struct MoveGrasp {
  int id = 0;
  Mask collide = 0;
  Fixed f3 = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< gripper at the assembled pose, world
};

/// A hold grasp: id, the parts that must be absent (fix), the parts whose motion it blocks, its contact count.
struct HoldGrasp {
  int id = 0;
  Mask fix = 0, blocks = 0;
  int contacts = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< gripper at the assembled pose, world
};

/// One part: precedence relations as masks (G edge before → after, i.e. SPEC u → v) and its grasps.
struct PartModel {
  std::string id;
  bool movable = false;         ///< has a disassembly direction (the base part is never moved)
  Mask succ = 0, pred = 0;      ///< G neighbours: succ = parts that must be removed before this one, directly
  Mask before = 0;              ///< parts_before: descendants in G (removed before this one)
  Mask after = 0;               ///< parts_after: ancestors in G (still present when this one is removed)
  Mask contact = 0;             ///< contact-graph neighbours
  std::vector<MoveGrasp> move;  ///< in GraspResult order (sorted by id)
  std::vector<HoldGrasp> hold;
  int move_words = 1, hold_words = 1;
};

/// Grasp pairs of (move part pm, hold part ph): the listed pairs with pm ∉ hold_move (the R-independent part of
/// valid()), both ways round, and f4 of every listed pair (row-major over by_move's set bits).
struct PairTable {
  BitMatrix by_move;                     ///< [move grasp of pm][hold grasp of ph]
  BitMatrix by_hold;                     ///< [hold grasp of ph][move grasp of pm]
  std::vector<std::uint32_t> row_start;  ///< index into f4 of by_move's first set bit per row
  std::vector<Fixed> f4;
};

/// The compiled, read-only problem.
struct Problem {
  int n = 0;
  Mask all = 0;
  std::vector<PartModel> parts;                   ///< sorted by id
  std::vector<std::unique_ptr<PairTable>> pairs;  ///< [pm * n + ph]; null when no pair is listed
  bool assembly_connected = true;                 ///< contact graph of all parts connected

  const PairTable* pair(int pm, int ph) const { return pairs[static_cast<std::size_t>(pm) * n + ph].get(); }
  bool connected(Mask m) const;
  /// Parts that may be removed next from `remaining` (SPEC 4.4): movable, parts_before gone, rest connected.
  Mask removable(Mask remaining) const;
  /// Parts that may hold while `pm` is removed, leaving `rest` (SPEC 4.5).
  Mask holders(Mask rest, int pm) const;
  /// f1 of removing pm from `present` (pm and ph included) while holding ph (SPEC 5.2).
  bool stable(Mask present, int pm, int ph) const;
  /// Move grasps of pm with collide_move ∩ rest = ∅, as bits.
  std::vector<std::uint64_t> move_ok(int pm, Mask rest) const;
  /// Hold grasps of ph with hold_fix ∩ rest = ∅, as bits.
  std::vector<std::uint64_t> hold_ok(int ph, Mask rest) const;
  /// f4 of the listed pair (move grasp c of pm, hold grasp d of ph).
  Fixed f4(int pm, int ph, int c, int d) const;
  std::string names(Mask m) const;  ///< "a, b, c" in index order
};

Problem build_problem(const Assembly& assembly, const PrecedenceResult& precedence, const GraspResult& grasps,
                      const Workcell& workcell);

/// The DP's choice for one hold node: the move node (state, grasp) and the previous hold node (state, grasp).
struct Back {
  int move_state = -1, move_grasp = -1, hold_state = -1, hold_grasp = -1;
};

/// Part-level hold state (remaining parts, held part) with its reachable hold grasps; index 0 is the root
/// (all parts, no part held, one pseudo grasp).
struct HoldState {
  Mask remaining = 0;
  int part = -1;
  std::vector<std::uint64_t> alive;  ///< reachable hold grasps of `part`
  std::vector<Score> value;          ///< DP value per grasp (alive ones)
  std::vector<Back> back;
  std::vector<int> next;  ///< move states, ascending
};

/// Part-level move state (parts remaining after the removal, removed part) with its reachable move grasps.
struct MoveState {
  Mask remaining = 0;
  int part = -1;
  std::vector<int> prev, next;                 ///< hold states, ascending
  std::vector<std::uint64_t> alive;            ///< reachable move grasps of `part`
  std::vector<Score> best_in;                  ///< best DP value of a previous hold node, per grasp
  std::vector<std::pair<int, int>> best_from;  ///< that hold node (state, grasp)
};

/// The layered grasp-level DAG: layer k holds the states with n − k parts left; states in a layer are sorted by
/// (remaining mask, part), which is the fixed order ties are resolved in.
struct Graph {
  std::vector<HoldState> holds;
  std::vector<MoveState> moves;
  std::vector<std::pair<int, int>> hold_layers, move_layers;  ///< [begin, end) per layer; move_layers[0] is empty
  SequenceCounters counters;
};

Graph build_graph(const Problem& problem, Executor& executor, const CancelToken& cancel, ProgressSink& progress);

/// The path to hold node (state, grasp) in disassembly order, with each step's scores.
std::vector<SequenceStep> backtrack(const Problem& problem, const Graph& graph, int state, int grasp);

/// Counts complete paths and fills the random baseline (SPEC-less: the paper's Table 2 comparison).
void random_baseline(const Problem& problem, const Graph& graph, const SequenceOptions& options,
                     const CancelToken& cancel, SequenceResult& result);

/// Fills status, message, partial_disassembly, remaining and blocked when no complete sequence exists.
void explain_infeasible(const Problem& problem, const Graph& graph, SequenceResult& result);

}  // namespace tandem::planner::sequence
