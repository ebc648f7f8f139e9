#include <flextune/sim/batch_kernel.hpp>
#include <flextune/sim/batch_oracle.hpp>
#include <flextune/sim/fast_oracle.hpp>
#include <flextune/sim/fast_runner.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

namespace flextune::sim {

namespace {

using lanes::Doubles;
using lanes::Mask;
using namespace fast::detail;
constexpr int W = lanes::kLanes;

// The runs of one group (one number of modes), handed out one at a time to the lanes of
// every thread.
struct Queue {
  std::span<const SimulationTask> tasks;
  std::vector<std::size_t> indices;  // into tasks and results
  std::atomic<std::size_t> next{0};
  std::vector<SimulationResult>* results = nullptr;

  const SimulationTask* take(std::size_t& index) {
    const std::size_t k = next.fetch_add(1);
    if (k >= indices.size()) return nullptr;
    index = indices[k];
    return &tasks[index];
  }
};

// W runs of dof coordinates, one per lane, advanced in lock step: every iteration takes
// one step of each lane's own size. Mirrors Runner::run (sim/fast_runner.hpp) without
// observation; the steps that need more than the common path (a sign that changed, a
// divergence bound, a non-finite state) are decided by the lane's own Runner on its data.
template <int dof>
class Lanes {
 public:
  static constexpr int n = dof;
  static constexpr std::size_t S = 2 * dof + 1;
  using V = rk::Vec<S>;
  using VD = std::array<Doubles, S>;
  using Scalar = Runner<dof, 1>;

  void run(Queue& queue, BatchIsa isa) {
    isa_ = isa;
    s_.controller.beta = Scalar::kControllerBeta;
    for (int l = 0; l < W; ++l) load(l, queue);
    while (busy_count_ > 0) iterate(queue);
  }

 private:
  struct Lane {
    bool busy = false;
    std::size_t index = 0;
    const SimulationOptions* options = nullptr;
    std::optional<Scalar> runner;
    // Evaluations and accepted steps of the rare paths (this file's code; the common ones
    // are counted in the lanes' state), kink crossings, the step budget.
    long rare_steps = 0, kinks = 0, rhs = 0, max_steps = 0;
    bool crossing = false;  // the step being taken is a redo ending at a crossing
    bool cross_last = false;
    int event = -1;
    double h_after = 0;  // the step size after the redo
    Deadline deadline;   // the run's wall-clock limit, from its load
  };

  LaneState<dof> s_;
  BatchIsa isa_ = BatchIsa::baseline;
  Lane lane_[W];
  int busy_count_ = 0;

  V lane_of(const VD& v, int l) const {
    V s;
    for (std::size_t i = 0; i < S; ++i) s[i] = v[i][l];
    return s;
  }
  static void set_lane(VD& v, int l, const V& s) {
    for (std::size_t i = 0; i < S; ++i) v[i][l] = s[i];
  }
  void set_sign(int l, int j, double s) {
    lane_[l].runner->sign_[j] = s;
    s_.sign[j][l] = s;
  }

  // Takes the next run of the queue into lane l (or leaves it idle): Runner::run's start.
  void load(int l, Queue& queue) {
    Lane& L = lane_[l];
    std::size_t index = 0;
    const SimulationTask* task = queue.take(index);
    if (task == nullptr) {
      L.busy = false;
      L.runner.reset();
      s_.busy[l] = s_.normal[l] = s_.watch[l] = 0;
      // Idle: a harmless state (zeros), stepped and ignored until the others finish.
      for (std::size_t i = 0; i < S; ++i) s_.y[i][l] = s_.st.k[0][i][l] = 0;
      s_.h[l] = 1e-4;
      return;
    }
    const SimulationOptions& o = task->options;
    L = Lane{};
    L.busy = true;
    L.index = index;
    L.options = &o;
    L.runner.emplace(*task->model, *fast::supported_gains(*task->law), o);
    Scalar& r = *L.runner;
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < n; ++c) {
        s_.p.a[i][c][l] = r.p_.a[i][c];
        s_.p.b[i][c][l] = r.p_.b[i][c];
      }
      s_.p.input[i][l] = r.p_.input[i];
      s_.p.phi[i][l] = r.p_.phi[i];
    }
    s_.p.kp[l] = r.p_.kp;
    s_.p.kd[l] = r.p_.kd;
    s_.p.kvc[l] = r.p_.kvc;
    s_.p.theta_ref[l] = r.p_.theta_ref;
    s_.p.u_max[l] = r.p_.u_max;
    s_.active_delta[l] = r.active_[kDelta] ? -1 : 0;
    s_.active_saturation[l] = r.active_[kBelowUpper] ? -1 : 0;
    for (int i = 0; i < 2 * n; ++i) s_.atol[i][l] = r.atol_[i];
    s_.rtol[l] = r.rtol_;
    s_.h_max[l] = r.h_max_;
    s_.t_final[l] = o.t_final_s;
    s_.max_error[l] = r.max_error_;
    s_.max_deflection[l] = r.max_deflection_;
    L.max_steps = o.integrator.max_steps;
    L.deadline = Deadline(o.wall_time_limit_s);
    s_.busy[l] = s_.normal[l] = -1;
    s_.watch[l] = std::isfinite(o.wall_time_limit_s) ? -1 : 0;
    s_.steps[l] = s_.rejections[l] = s_.flips[l] = 0;
    s_.max_steps[l] = static_cast<double>(o.integrator.max_steps);

    V y{};
    for (int i = 0; i < n; ++i) {
      if (!o.initial_positions.empty()) y[i] = o.initial_positions[i];
      if (!o.initial_rates.empty()) y[n + i] = o.initial_rates[i];
    }
    for (int j = 0; j < kSwitchCount; ++j) {
      if (r.active_[j]) r.sign_[j] = r.switching(j, y) < 0 ? -1.0 : 1.0;
      s_.sign[j][l] = r.sign_[j];
    }
    V k0;
    r.rhs(0.0, y, k0);
    set_lane(s_.y, l, y);
    set_lane(s_.st.k[0], l, k0);
    s_.t[l] = 0;
    s_.h[l] = std::min(1e-4, o.t_final_s);
    s_.rejected_last[l] = 0;
    s_.controller.err_old[l] = 1e-4;
    ++busy_count_;
    prepare(l, queue);
  }

  // The run in lane l has ended: its result, then the next run.
  void finish(int l, Queue& queue, bool stable, bool solver_failure, std::string reason,
              bool time_limit = false) {
    Lane& L = lane_[l];
    fast::Outcome out;
    out.stable = stable;
    out.solver_failure = solver_failure;
    out.time_limit = time_limit;
    out.stop_reason = std::move(reason);
    out.t_end_s = s_.t[l];
    const V y = lane_of(s_.y, l);
    out.state.assign(y.begin(), y.begin() + 2 * n);
    out.integrals.assign(1, std::exp(s_.t[l]) * y[2 * n]);
    const long steps = static_cast<long>(s_.steps[l]);
    const long rejected = static_cast<long>(s_.rejections[l]);
    out.rhs_evaluations = L.rhs + (rk::kStepEvaluations + 1) * (steps - L.rare_steps) +
                          rk::kStepEvaluations * rejected + L.runner->rhs_count_;
    out.steps = steps;
    out.rejected_steps = rejected;
    out.kink_crossings = L.kinks;
    (*queue.results)[L.index] = fast::criterion_result(std::move(out), *L.options);
    --busy_count_;
    load(l, queue);
  }

  // Runner::run's loop head for lane l, its first half: the end, the clock, the step
  // budget; true when the run has ended (and the lane taken the next one).
  bool ended(int l, Queue& queue) {
    Lane& L = lane_[l];
    if (s_.t[l] >= s_.t_final[l]) {
      finish(l, queue, true, false, "");
      return true;
    }
    // As Runner::run checks it: at every pass, rejected steps included.
    if (L.deadline.passed()) {
      finish(l, queue, false, false, L.deadline.reason(s_.t[l], s_.t_final[l]), true);
      return true;
    }
    if (static_cast<long>(s_.steps[l]) >= L.max_steps) {
      finish(
          l, queue, false, true,
          "dop853: more than max_steps = " + std::to_string(L.max_steps) + " steps before t_final");
      return true;
    }
    return false;
  }

  // The whole loop head (t < t_final): the above, then the step cap and the last step
  // ending exactly at t_final. advance() does the same for the lanes of the common path.
  void prepare(int l, Queue& queue) {
    if (ended(l, queue)) return;
    double h = s_.h[l];
    const double t = s_.t[l], t_final = s_.t_final[l];
    if (h > s_.h_max[l]) h = s_.h_max[l];
    bool last = false;
    if (t + h >= t_final - 1e-12 * t_final) {
      h = t_final - t;
      last = true;
    }
    s_.h[l] = h;
    s_.last[l] = last ? -1 : 0;
  }

  // A lane whose accepted step needs more than the common path: Runner::run's decisions,
  // on the lane's data.
  void special(int l, Queue& queue, double h_next, bool finite, bool error_out, bool deflection_out,
               bool stage_mismatch) {
    Lane& L = lane_[l];
    Scalar& r = *L.runner;
    L.rhs += rk::kStepEvaluations;
    const V y = lane_of(s_.y, l), y_new = lane_of(s_.y_new, l);
    const double t = s_.t[l], h = s_.h[l];
    const bool last = s_.last[l] != 0;
    if (!finite) {
      s_.t[l] = t + h;
      set_lane(s_.y, l, y_new);
      finish(l, queue, false, false, "the state became non-finite");
      return;
    }
    int switched = -1, wrong_start = -1;
    for (int j = 0; j < kSwitchCount; ++j) {
      if (!r.active_[j]) continue;
      const double g1 = r.switching(j, y_new);
      if (g1 == 0 || (g1 < 0) == (r.sign_[j] < 0)) continue;
      const double g0 = r.switching(j, y);
      if (g0 == 0 || (g0 < 0) == (g1 < 0)) {
        wrong_start = j;
      } else if (switched < 0) {
        switched = j;
      } else {
        switched = kSwitchCount;
      }
    }
    if (wrong_start >= 0 && s_.flips[l] < 4) {
      set_sign(l, wrong_start, -r.sign_[wrong_start]);
      s_.flips[l] += 1;
      V k0;
      r.rhs(t, y, k0);
      set_lane(s_.st.k[0], l, k0);
      prepare(l, queue);
      return;
    }
    if (switched < 0 && stage_mismatch) switched = kSwitchCount;
    L.rhs += 1;  // k[12] = f(t + h, y_new), taken with the others
    const auto accept = [&](bool reset_flips) {
      s_.t[l] = last ? s_.t_final[l] : t + h;
      set_lane(s_.y, l, y_new);
      for (std::size_t i = 0; i < S; ++i) s_.st.k[0][i][l] = s_.st.k[12][i][l];
      s_.steps[l] += 1;
      ++L.rare_steps;
      if (reset_flips) s_.flips[l] = 0;
      s_.rejected_last[l] = 0;
      s_.h[l] = h_next;
      prepare(l, queue);
    };
    if (!error_out && !deflection_out && switched < 0) {
      accept(true);
      return;
    }
    rk::Stages<S> st;
    for (int k = 0; k <= 12; ++k) st.k[k] = lane_of(s_.st.k[k], l);
    rk::Dense<S> dense;
    auto f = [&r](double tt, const V& z, V& dz) { r.rhs(tt, z, dz); };
    // Only q's coefficients when δ is the one function to locate (the usual crossing; the
    // others read θ or every coordinate): the other 5 of N = 2's 7 components' were ~40 %
    // of the interpolant's multiplications (BM_Batch/2: 2-5 % a run, docs/performance.md).
    const auto [first, end] = r.located_components(error_out, deflection_out);
    rk::dense(f, t, h, y, y_new, st, dense, first, end);
    double earliest = 2.0;
    const int event = r.locate_event(t, h, dense, error_out, deflection_out, earliest);
    if (event < 0) {
      accept(false);  // as Runner::run: the flip guard is not reset on this path
      return;
    }
    if (event >= kSwitchCount) {
      const double t_cross = t + earliest * h;
      V y_cross;
      dense.at(t_cross, y_cross);
      set_lane(s_.y, l, y_cross);
      s_.t[l] = t_cross;
      finish(l, queue, false, false,
             event == kSwitchCount ? "|theta - theta_ref| exceeded its bound"
                                   : "|tip deflection| exceeded its bound");
      return;
    }
    // Redo the step to end just past the crossing (the next iteration), sign still held.
    L.crossing = true;
    s_.normal[l] = 0;
    L.event = event;
    L.cross_last = last && earliest >= 1.0;
    L.h_after = h;  // as Runner::run: the step was accepted at h, the next one tries h
    s_.h[l] = earliest * h;
  }

  // The redo of lane l has been stepped: end there, flip the sign.
  void end_crossing(int l, Queue& queue) {
    Lane& L = lane_[l];
    Scalar& r = *L.runner;
    L.rhs += rk::kStepEvaluations;
    const double t = L.cross_last ? s_.t_final[l] : s_.t[l] + s_.h[l];
    const V y = lane_of(s_.y_new, l);
    s_.t[l] = t;
    set_lane(s_.y, l, y);
    set_sign(l, L.event, -r.sign_[L.event]);
    V k0;
    r.rhs(t, y, k0);
    set_lane(s_.st.k[0], l, k0);
    s_.steps[l] += 1;
    ++L.rare_steps;
    ++L.kinks;
    s_.flips[l] = 0;
    s_.rejected_last[l] = 0;
    s_.h[l] = L.h_after;
    L.crossing = false;
    s_.normal[l] = -1;
    prepare(l, queue);
  }

  // One iteration: advance() steps every lane and prepares those of the common path for
  // the next; only the lanes it marks need their own code here. (Before, every lane went
  // through this loop's branches and prepare() at every iteration: 10 % of the batch's time
  // at N = 2, perf; docs/performance.md.)
  void iterate(Queue& queue) {
    switch (isa_) {
      case BatchIsa::avx512:
        advance_avx512(s_);
        break;
      case BatchIsa::avx2:
        advance_avx2(s_);
        break;
      default:
        advance_baseline(s_);
    }
    const Mask attention = s_.attention;
    for (int l = 0; l < W; ++l) {
      if (attention[l] == 0) continue;
      Lane& L = lane_[l];
      if (L.crossing) {
        end_crossing(l, queue);
      } else if (s_.underflow[l] != 0) {
        finish(l, queue, false, true,
               "dop853: step size underflow at t = " + std::to_string(s_.t[l]) + " s");
      } else if (!s_.accepted[l] || s_.plain[l]) {
        ended(l, queue);  // the step cap is advance()'s
      } else {
        special(l, queue, s_.h_next[l], s_.finite[l] != 0, s_.error_out[l] != 0,
                s_.deflection_out[l] != 0, s_.mismatch[l] != 0);
      }
    }
  }
};

template <int dof>
void run_lanes(Queue& queue, BatchIsa isa) {
  const auto lanes = std::make_unique<Lanes<dof>>();
  lanes->run(queue, isa);
}

void run_group(int dof, Queue& queue, BatchIsa isa) {
  switch (dof) {
    case 2:
      return run_lanes<2>(queue, isa);
    case 3:
      return run_lanes<3>(queue, isa);
    case 4:
      return run_lanes<4>(queue, isa);
    case 5:
      return run_lanes<5>(queue, isa);
    case 6:
      return run_lanes<6>(queue, isa);
    default:
      throw std::logic_error("batch oracle: no lanes for " + std::to_string(dof) + " coordinates");
  }
}

}  // namespace

const char* batch_isa_name(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::best:
      return "best";
    case BatchIsa::baseline:
      return "baseline";
    case BatchIsa::avx2:
      return "avx2";
    case BatchIsa::avx512:
      return "avx512";
  }
  return "?";
}

bool batch_isa_supported(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
    case BatchIsa::avx2:
      return __builtin_cpu_supports("avx2");
    default:
      return true;
  }
}

BatchIsa best_batch_isa() {
  static const BatchIsa best = batch_isa_supported(BatchIsa::avx512) ? BatchIsa::avx512
                               : batch_isa_supported(BatchIsa::avx2) ? BatchIsa::avx2
                                                                     : BatchIsa::baseline;
  return best;
}

bool batchable(const SimulationTask& task) {
  const SimulationOptions& o = task.options;
  return task.model != nullptr && task.law != nullptr &&
         o.integrator.method == ode::Method::dop853 && !o.secondary_criteria &&
         !o.time_domain_metrics && o.sample_interval_s == 0 && task.model->dof() >= 2 &&
         task.model->dof() <= 6 && fast::supported_gains(*task.law).has_value();
}

std::vector<SimulationResult> simulate_batch(std::span<const SimulationTask> tasks,
                                             const BatchOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const BatchIsa isa = options.isa == BatchIsa::best ? best_batch_isa() : options.isa;
  if (!batch_isa_supported(isa)) {
    throw std::invalid_argument(std::string("simulate_batch: this processor has no ") +
                                batch_isa_name(isa));
  }
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].model == nullptr || tasks[i].law == nullptr) {
      throw std::invalid_argument("simulate_batch: task " + std::to_string(i) +
                                  " has no model or no law");
    }
    tasks[i].options.validate(*tasks[i].model);
  }
  std::vector<SimulationResult> results(tasks.size());
  // One queue per number of coordinates (lanes share theirs); the rest run alone.
  std::vector<std::unique_ptr<Queue>> groups;
  auto singles = std::make_unique<Queue>();
  singles->tasks = tasks;
  singles->results = &results;
  for (int dof = 2; dof <= 6; ++dof) {
    auto q = std::make_unique<Queue>();
    q->tasks = tasks;
    q->results = &results;
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      if (tasks[i].model->dof() == dof && batchable(tasks[i])) q->indices.push_back(i);
    }
    if (q->indices.size() == 1) {
      singles->indices.push_back(q->indices[0]);  // one run: the single path is cheaper
    } else if (!q->indices.empty()) {
      groups.push_back(std::move(q));
    }
  }
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (!batchable(tasks[i])) singles->indices.push_back(i);
  }

  std::size_t lane_runs = 0;
  for (const auto& g : groups) lane_runs += g->indices.size();
  unsigned threads =
      options.threads ? options.threads : std::max(1U, std::thread::hardware_concurrency());
  const std::size_t useful =
      std::max<std::size_t>(1, (lane_runs + W - 1) / W + (singles->indices.empty() ? 0 : 1));
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, useful));

  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto work = [&] {
    try {
      for (const auto& g : groups) {
        run_group(tasks[g->indices[0]].model->dof(), *g, isa);
      }
      std::size_t index = 0;
      while (const SimulationTask* t = singles->take(index)) {
        results[index] = simulate(*t->model, *t->law, t->options);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (auto& r : results) r.wall_time_s = wall / static_cast<double>(tasks.size());
  return results;
}

}  // namespace flextune::sim
