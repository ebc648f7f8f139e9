#include <flextune/sim/grid_metrics.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <utility>

namespace flextune::sim::detail {
namespace {

// A grid point as the accumulator sees it.
struct Point {
  double t_s, theta_rad, x, abs_u_V, abs_delta_m;  // x = θ/θref
};

class LoggedGrid {
 public:
  LoggedGrid(const GridSpec& grid, const std::vector<fast::LoggedStep>& steps,
             const fast::StepStates& states,
             const std::function<GridSample(double, const double*)>& sample)
      : grid_(grid), steps_(steps), states_(states), sample_(sample), eps_(1e-9 * grid.t_final_s) {
    assign_tail();
  }

  std::size_t size() const { return steps_.size(); }
  const fast::StepBounds& bounds(std::size_t i) const { return steps_[i].bounds; }
  /// No point of step i is reported later than this.
  double latest_time(std::size_t i) const { return limit(i); }

  /// The grid indices of step i's points, first(i)..last(i) (none: last < first).
  long first(std::size_t i) const {
    if (i >= tail_) return tail_first_[i - tail_];
    return i == 0 ? 1 : last_at_or_before(limit(i - 1)) + 1;
  }
  long last(std::size_t i) const {
    return i >= tail_ ? tail_last_[i - tail_] : last_at_or_before(limit(i));
  }
  bool empty(std::size_t i) const { return last(i) < first(i); }

  Point make_point(double t_s, const double* state) const {
    const GridSample s = sample_(t_s, state);
    return {t_s, s.theta_rad, s.theta_rad / grid_.theta_ref_rad, std::fabs(s.u_V),
            std::fabs(s.delta_m)};
  }

  /// Grid point k of step i (first(i) ≤ k ≤ last(i)); from the step's end state when it is
  /// at its end, else from its recomputed interpolant.
  Point point(std::size_t i, long k) const {
    if (const std::vector<Point>* p = cached(i))
      return (*p)[static_cast<std::size_t>(k - first(i))];
    const double target = metric_time(k);
    if (at_end(i, target)) return make_point(steps_[i].t_end_s, states_.end_state(i));
    return make_point(target, states_.interpolant(i, target));
  }

  /// Every grid point of step i, in time order (computed once).
  const std::vector<Point>& points(std::size_t i) {
    if (const std::vector<Point>* p = cached(i)) return *p;
    std::vector<Point> p;
    const long k0 = first(i), k1 = last(i);
    if (k1 >= k0) p.reserve(static_cast<std::size_t>(k1 - k0 + 1));
    for (long k = k0; k <= k1; ++k) p.push_back(point(i, k));
    cache_.emplace_back(i, std::move(p));
    return cache_.back().second;
  }

 private:
  const GridSpec& grid_;
  const std::vector<fast::LoggedStep>& steps_;
  const fast::StepStates& states_;
  const std::function<GridSample(double, const double*)>& sample_;
  const double eps_;
  // The steps from `tail_` on, near t_final or where the run diverged, with their indices.
  std::size_t tail_ = 0;
  std::vector<long> tail_first_, tail_last_;
  // The steps evaluated (a handful): a list, not a table over all steps.
  // (a deque: points() hands out references that later evaluations must not move).
  std::deque<std::pair<std::size_t, std::vector<Point>>> cache_;

  const std::vector<Point>* cached(std::size_t i) const {
    for (const auto& c : cache_) {
      if (c.first == i) return &c.second;
    }
    return nullptr;
  }
  // The simulator's grid: computed, not accumulated.
  double metric_time(long k) const {
    return std::min(grid_.t_final_s, static_cast<double>(k) * grid_.interval_s);
  }
  double limit(std::size_t i) const { return steps_[i].t_end_s + eps_; }
  bool diverged_in(std::size_t i) const { return std::isfinite(steps_[i].t_stop_s); }
  bool at_end(std::size_t i, double target) const {
    return !diverged_in(i) && target >= steps_[i].t_end_s - eps_;
  }
  bool in_tail(std::size_t i) const {
    return diverged_in(i) || !(limit(i) < grid_.t_final_s - eps_);
  }
  // The last grid index whose time is ≤ `lim` (< t_final − eps: the clamped times at
  // t_final are beyond it); the times are non-decreasing in k.
  long last_at_or_before(double lim) const {
    long k = std::max(0L, static_cast<long>(std::floor(lim / grid_.interval_s)));
    while (k > 0 && metric_time(k) > lim) --k;
    while (metric_time(k + 1) <= lim) ++k;
    return k;
  }

  // Which grid points each step observed in the run (fast_runner.hpp, observe_step, with
  // the simulator's next_time, which ends after the point at t_final): those in
  // (previous end + eps, end + eps]. Point 0 (t = 0) is observed before the run. For a
  // step ending more than 2 eps before t_final that is last_at_or_before(its end + eps);
  // the steps after (their point at t_final ends the observation) and the one in which the
  // run diverged (the points before its t_stop) are counted point by point, as the run did.
  void assign_tail() {
    tail_ = steps_.size();
    while (tail_ > 0 && in_tail(tail_ - 1)) --tail_;
    const double t_final = grid_.t_final_s;
    long next = tail_ == 0 ? 1 : last_at_or_before(limit(tail_ - 1)) + 1;
    bool final_observed = false;
    for (std::size_t i = tail_; i < steps_.size(); ++i) {
      tail_first_.push_back(next);
      const fast::LoggedStep& s = steps_[i];
      while (!final_observed) {
        const double target = metric_time(next);
        if (diverged_in(i) ? !(target < s.t_stop_s) : !(target <= limit(i))) break;
        const double t_obs = at_end(i, target) ? s.t_end_s : target;
        ++next;
        if (t_obs >= t_final - eps_) final_observed = true;
      }
      tail_last_.push_back(next - 1);
    }
  }
};

}  // namespace

criterion::StepMetrics grid_metrics(
    const GridSpec& grid, const double* initial_state, const std::vector<fast::LoggedStep>& steps,
    const fast::StepStates& states,
    const std::function<GridSample(double t_s, const double* state)>& sample) {
  LoggedGrid g(grid, steps, states, sample);
  const double ref = grid.theta_ref_rad;
  const Point p0 = g.make_point(0.0, initial_state);

  // The last grid point of the run.
  std::size_t last_step = g.size();
  for (std::size_t i = g.size(); i-- > 0;) {
    if (!g.empty(i)) {
      last_step = i;
      break;
    }
  }
  const bool only_p0 = last_step == g.size();
  const Point p_last = only_p0 ? p0 : g.point(last_step, g.last(last_step));

  // Peaks (the accumulator's std::max from the same first values).
  double peak_x = p0.x, peak_u = std::max(0.0, p0.abs_u_V), peak_delta = p0.abs_delta_m;
  auto absorb = [&](const Point& p) {
    peak_x = std::max(peak_x, p.x);
    peak_u = std::max(peak_u, p.abs_u_V);
    peak_delta = std::max(peak_delta, p.abs_delta_m);
  };
  absorb(p_last);
  auto x_high = [&](const fast::StepBounds& b) {
    return std::max(b.theta_lo_rad / ref, b.theta_hi_rad / ref);
  };
  // The step of the highest bound first (its points usually raise the peak above most
  // other steps' bounds), then the others whose bound exceeds the peak, highest first;
  // `bound` of a step index, `take` fed each point of the steps evaluated (it raises peak).
  std::vector<double> bound_of(g.size());
  std::vector<std::pair<double, std::size_t>> heap;
  auto branch_and_bound = [&](auto&& bound, const double& peak, auto&& take) {
    std::size_t top = g.size();
    double top_bound = peak;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const double b = bound_of[i] = bound(i);
      if (b > top_bound) {
        top_bound = b;
        top = i;
      }
    }
    if (top == g.size()) return;
    for (const Point& p : g.points(top)) take(p);
    heap.clear();
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (bound_of[i] > peak && i != top) heap.emplace_back(bound_of[i], i);
    }
    std::make_heap(heap.begin(), heap.end());
    while (!heap.empty() && heap.front().first > peak) {
      const std::size_t i = heap.front().second;
      std::pop_heap(heap.begin(), heap.end());
      heap.pop_back();
      for (const Point& p : g.points(i)) take(p);
    }
  };
  branch_and_bound([&](std::size_t i) { return x_high(g.bounds(i)); }, peak_x, absorb);
  branch_and_bound([&](std::size_t i) { return g.bounds(i).abs_u_hi_V; }, peak_u, absorb);
  branch_and_bound([&](std::size_t i) { return g.bounds(i).abs_delta_hi_m; }, peak_delta, absorb);

  // Rise: the first point at `level` or above and the one before it, interpolated as the
  // accumulator does; NaN if never.
  auto first_at = [&](double level) {
    if (!(p0.x < level)) return 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (!(x_high(g.bounds(i)) >= level) || g.empty(i)) continue;
      const std::vector<Point>& pts = g.points(i);
      for (std::size_t j = 0; j < pts.size(); ++j) {
        const Point& p = pts[j];
        if (p.x < level) continue;
        Point prev =
            p0;  // the point before: in this step, the last earlier one with points, or t = 0
        if (j > 0) {
          prev = pts[j - 1];
        } else {
          for (std::size_t e = i; e-- > 0;) {
            if (!g.empty(e)) {
              prev = g.point(e, g.last(e));
              break;
            }
          }
        }
        return p.x == prev.x ? p.t_s
                             : prev.t_s + (level - prev.x) / (p.x - prev.x) * (p.t_s - prev.t_s);
      }
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  const double t10 = first_at(0.1), t90 = first_at(0.9);

  // Settling: the last point outside the band, backwards past the steps inside it.
  const double band = grid.band_fraction * std::fabs(ref);
  auto outside = [&](const Point& p) { return std::fabs(ref - p.theta_rad) > band; };
  const double not_settled = std::numeric_limits<double>::infinity();
  double settling = 0.0;
  if (outside(p_last)) {
    settling = not_settled;
  } else {
    bool found = false;
    for (std::size_t i = g.size(); !found && i-- > 0;) {
      const fast::StepBounds& b = g.bounds(i);
      if (std::fabs(ref - b.theta_lo_rad) <= band && std::fabs(ref - b.theta_hi_rad) <= band) {
        continue;
      }
      if (g.empty(i)) continue;
      const std::vector<Point>& pts = g.points(i);
      for (std::size_t j = pts.size(); j-- > 0;) {
        if (outside(pts[j])) {
          settling = pts[j].t_s;  // not the last point: that one is inside
          found = true;
          break;
        }
      }
    }
    // Point 0 outside or none: 0 either way (the accumulator's last_outside_t_ = 0).
  }

  // The settling-bound excess: the largest |e|/band over the points after the bound and the
  // last point (which counts whatever the bound, as in the accumulator), by the same branch
  // and bound over the steps that end after the bound.
  criterion::StepMetrics m;
  if (const double bound_s = grid.settling_bound_s; !std::isnan(bound_s)) {
    const auto ratio = [&](double theta_rad) { return std::fabs(ref - theta_rad) / band; };
    double peak_ratio = ratio(p_last.theta_rad);
    branch_and_bound(
        [&](std::size_t i) {
          const fast::StepBounds& b = g.bounds(i);
          return g.latest_time(i) > bound_s ? std::max(ratio(b.theta_lo_rad), ratio(b.theta_hi_rad))
                                            : -std::numeric_limits<double>::infinity();
        },
        peak_ratio,
        [&](const Point& p) {
          if (p.t_s > bound_s) peak_ratio = std::max(peak_ratio, ratio(p.theta_rad));
        });
    m.settling_bound_excess = peak_ratio - 1.0;
  }
  m.overshoot_percent = std::max(0.0, 100.0 * (peak_x - 1.0));
  m.settling_time_s = settling;
  m.rise_time_s =
      std::isnan(t10) || std::isnan(t90) ? std::numeric_limits<double>::infinity() : t90 - t10;
  m.peak_abs_command_V = peak_u;
  m.final_error_rad = std::fabs(ref - p_last.theta_rad);
  m.peak_tip_deflection_m = peak_delta;
  m.peak_theta_rad = peak_x * ref;
  return m;
}

}  // namespace flextune::sim::detail
