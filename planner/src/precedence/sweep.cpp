// Straight-line sweep check by probe segments ("ray probes").
//
// Method: while the mover translates by t·d, t ∈ [0, T], a probe point x of its surface traces the segment
// x → x + T·d; a probe y of a fixed part's surface traces y → y − T·d relative to the mover at its assembled pose.
// Each segment is cut at its crossings with the other part's surface (CGAL AABB tree), so each piece between
// crossings lies wholly inside or outside that part, decided by one inside test at its middle. Depth along a piece
// is 1-Lipschitz in t and 0 at a crossing, so pieces too short to hold a depth beyond the allowance are skipped, and
// inside pieces are sampled with the distance (SolidQuery::distance) at steps chosen so that no point between
// samples can be deeper than allowance + tolerance. The check is exact in t: a thin wall cannot fall between steps.
//
// Guarantee: with probes within r of every surface point (probes.cpp) and depth samples within `tolerance`, a
// penetration of one part's surface into the other deeper than allowance + r + tolerance is always found (the probe
// nearest the deepest point is at least that deep minus r, by Lipschitz continuity of the signed distance). The
// planner makes r + tolerance ≤ probe_spacing. Pieces lying in a face of the other part (coplanar sliding, the
// common case of CAD contact) are on its surface, depth 0, and skipped. Caveat: a crossing that rounding drops
// exactly at a shared triangle edge can merge two pieces; the samples of the merged piece still see any deep part
// unless its inside test lands outside.
#include "sweep.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace tandem::planner::precedence {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Slab test: does the segment a → a + v meet the box?
bool segment_meets_box(const Eigen::Vector3d& a, const Eigen::Vector3d& v, const Aabb& box) {
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(v[k]) < 1e-300) {
      if (a[k] < box.min[k] || a[k] > box.max[k]) return false;
      continue;
    }
    double t0 = (box.min[k] - a[k]) / v[k], t1 = (box.max[k] - a[k]) / v[k];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  return true;
}

// One probe segment to cast: probe `index` of the mover (against the target) or of the target (against the mover).
struct Cast {
  std::size_t target;
  bool mover_probe;
  std::size_t index;
};

// The probes of one side whose segment can meet the other part's box, produced lazily in probe order: a blocked
// direction usually stops after a few casts, before most probes were even looked at.
class CastStream {
 public:
  CastStream(const SweepPart& from, const Eigen::Vector3d& v, const Aabb& box, const Aabb& reach, std::size_t target,
             bool mover_probe)
      : from_(from), v_(v), box_(box), target_(target), mover_probe_(mover_probe) {
    // Few candidates near a small box: take them from the grid; otherwise walk all probes.
    use_ids_ = from.grid.query(reach, ids_, from.probes.size() / 4);
  }
  std::optional<Cast> next() {
    const std::size_t n = use_ids_ ? ids_.size() : from_.probes.size();
    while (pos_ < n) {
      const std::size_t i = use_ids_ ? ids_[pos_] : pos_;
      ++pos_;
      if (segment_meets_box(from_.probes[i], v_, box_)) return Cast{target_, mover_probe_, i};
    }
    return std::nullopt;
  }

 private:
  const SweepPart& from_;
  Eigen::Vector3d v_;
  Aabb box_;
  std::size_t target_;
  bool mover_probe_;
  bool use_ids_ = false;
  std::vector<std::uint32_t> ids_;
  std::size_t pos_ = 0;
};

fcl::CollisionObjectd fcl_object(const Part& part, const Eigen::Vector3d& offset) {
  fcl::Transform3d pose = fcl::Transform3d::Identity();
  pose.translation() = offset;
  return fcl::CollisionObjectd(std::const_pointer_cast<Bvh>(part.bvh), pose);
}

}  // namespace

Aabb shifted(const Aabb& box, const Eigen::Vector3d& offset) { return {box.min + offset, box.max + offset}; }

double aabb_gap(const Aabb& a, const Aabb& b) {
  const Eigen::Vector3d gap = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0);
  return gap.norm();
}

double aabb_clear_time(const Aabb& mover, const Eigen::Vector3d& dir, const Aabb& fixed, double margin) {
  double best = kInf;
  for (int k = 0; k < 3; ++k) {
    if (dir[k] > 1e-12) best = std::min(best, (fixed.max[k] + margin - mover.min[k]) / dir[k]);
    if (dir[k] < -1e-12) best = std::min(best, (fixed.min[k] - margin - mover.max[k]) / dir[k]);
  }
  return std::max(0.0, best);
}

std::optional<Witness> sweep(const SweepQuery& q, const std::vector<SweepTarget>& targets, Tally& tally,
                             const CancelToken& cancel) {
  const SweepPart& mover = *q.mover;
  const Eigen::Vector3d travel = q.t_end * q.dir;
  const Aabb& mbox = mover.part->stats.aabb;
  Aabb swept = mbox;
  swept.extend(mbox.min + travel), swept.extend(mbox.max + travel);

  // Segments that can enter the other part at all, per target and side, interleaved so that a blocked direction is
  // found early whichever target blocks it.
  std::vector<CastStream> streams;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const SweepPart& f = *targets[k].part;
    const Aabb& fbox = f.part->stats.aabb;
    if (!fbox.overlaps(swept)) continue;
    // A mover probe can reach f's box only from f's box swept back by the travel.
    Aabb reach = fbox;
    reach.extend(fbox.min - travel), reach.extend(fbox.max - travel);
    streams.emplace_back(mover, travel, fbox, reach, k, true);
    streams.emplace_back(f, -travel, mbox, swept, k, false);
  }
  std::vector<bool> done(streams.size(), false);
  std::size_t live = streams.size(), turn = 0, casts = 0;
  auto next_cast = [&]() -> std::optional<Cast> {
    while (live > 0) {
      const std::size_t s = turn++ % streams.size();
      if (done[s]) continue;
      if (auto c = streams[s].next()) return c;
      done[s] = true, --live;
    }
    return std::nullopt;
  };

  std::optional<Witness> best;
  double limit = q.t_accept;  // witnesses beyond are of no interest
  std::vector<double> cross;
  std::vector<std::pair<double, double>> on_surface;
  while (!q.max_casts || casts < q.max_casts) {
    const auto next = next_cast();
    if (!next) break;
    if ((casts++ & 63) == 0) cancel.throw_if_cancelled();
    const Cast& cast = *next;
    const SweepTarget& target = targets[cast.target];
    const SolidQuery& solid = cast.mover_probe ? *target.part->solid : *mover.solid;
    const Eigen::Vector3d& start = cast.mover_probe ? mover.probes[cast.index] : target.part->probes[cast.index];
    const Eigen::Vector3d v = cast.mover_probe ? travel : Eigen::Vector3d(-travel);
    const double allowance = target.allowance, tol = q.tolerance;
    ++tally.rays;
    solid.segment_crossings(start, start + v, cross, on_surface);
    // The segment ends where the parts' boxes are clear, so its last piece is outside; no crossing: all outside.
    for (std::size_t i = 0; i + 1 <= cross.size(); ++i) {
      const double t_lo = (i == 0 ? 0.0 : cross[i - 1]) * q.t_end, t_hi = cross[i] * q.t_end;
      if (t_lo > limit) break;
      const double d_lo = i == 0 ? target.initial_depth : 0.0;  // the assembled pose holds at most the initial depth
      if (0.5 * (d_lo + (t_hi - t_lo)) <= allowance) continue;     // Lipschitz: cannot get deeper than that
      const double t_mid = 0.5 * (t_lo + t_hi), u_mid = t_mid / q.t_end;
      if (std::any_of(on_surface.begin(), on_surface.end(),
                      [&](const auto& s) { return s.first <= u_mid && u_mid <= s.second; }))
        continue;
      ++tally.depth_queries;
      if (!solid.inside(start + (t_mid / q.t_end) * v)) continue;
      auto depth_at = [&](double t) {
        ++tally.depth_queries;
        return solid.distance(start + (t / q.t_end) * v);
      };
      auto found = [&](double t) {
        best = Witness{t, cast.target};
        limit = std::min(limit, t);
      };
      if (!q.earliest && t_mid <= limit && depth_at(t_mid) > allowance) {
        found(t_mid);
        break;
      }
      // March: a sample of depth D ≤ allowance bounds every point within allowance + tol − D of it by
      // allowance + tol; the piece's ends are bounded by their own depths.
      double covered = t_lo + (allowance + tol - d_lo);
      const double stop = std::min(t_hi - (allowance + tol), limit);
      bool hit = false;
      while (covered < stop) {
        const double t = std::min(covered + tol, t_hi);
        const double d = depth_at(t);
        if (d > allowance) {
          if (t <= limit) found(t), hit = true;
          break;
        }
        covered = t + (allowance + tol - d);
      }
      if (hit) break;
    }
    if (best && !q.earliest) return best;
  }
  return best;
}

double min_distance(const Part& mover, const Eigen::Vector3d& offset, const std::vector<const Part*>& fixed,
                    double cutoff, double abs_err, Tally& tally) {
  const Aabb box = shifted(mover.stats.aabb, offset);
  std::vector<std::pair<double, const Part*>> near;
  for (const Part* f : fixed) {
    const double gap = aabb_gap(box, f->stats.aabb);
    if (gap < cutoff) near.emplace_back(gap, f);
  }
  // Closest boxes first; a cheap collide() settles touching pairs, which are the slowest distance queries.
  std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : a.second->id < b.second->id;
  });
  fcl::CollisionObjectd om = fcl_object(mover, offset);
  for (const auto& [gap, f] : near) {
    fcl::CollisionObjectd of = fcl_object(*f, Eigen::Vector3d::Zero());
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    ++tally.collision_queries;
    if (fcl::collide(&om, &of, request, result) > 0) return 0.0;
  }
  double best = cutoff;
  for (const auto& [gap, f] : near) {
    if (gap >= best) break;
    fcl::CollisionObjectd of = fcl_object(*f, Eigen::Vector3d::Zero());
    fcl::DistanceRequestd request;
    request.abs_err = abs_err;  // the result may exceed the true distance by up to abs_err
    fcl::DistanceResultd result;
    ++tally.collision_queries;
    fcl::distance(&om, &of, request, result);
    best = std::min(best, std::max(0.0, result.min_distance - abs_err));
  }
  return best;
}

double removal_distance(const Part& mover, const Eigen::Vector3d& dir, const std::vector<const Part*>& fixed,
                        double t_start, double t_cap, double min_sep, double floor, Tally& tally,
                        const CancelToken& cancel) {
  double t = t_start;
  while (t < t_cap) {
    cancel.throw_if_cancelled();
    const double d = min_distance(mover, t * dir, fixed, min_sep, floor, tally);
    if (d >= min_sep) return t;
    t += std::max(min_sep - d, floor);
  }
  return t_cap;
}

}  // namespace tandem::planner::precedence
