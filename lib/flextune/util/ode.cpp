#include <flextune/util/fast_nvector.hpp>
#include <flextune/util/number_text.hpp>
#include <flextune/util/ode.hpp>
#include <flextune/util/sundials.hpp>

#include <arkode/arkode_erkstep.h>
#include <cvodes/cvodes.h>
#include <cvodes/cvodes_ls.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace flextune::ode {

Method parse_method(const std::string& name) {
  if (name == "cvode-adams") return Method::cvode_adams;
  if (name == "cvode-bdf") return Method::cvode_bdf;
  if (name == "arkode-erk") return Method::arkode_erk;
  if (name == "dop853") return Method::dop853;
  throw std::invalid_argument("unknown integrator '" + name +
                              "' (expected cvode-adams, cvode-bdf, arkode-erk or dop853)");
}

std::string method_name(Method method) {
  switch (method) {
    case Method::cvode_adams:
      return "cvode-adams";
    case Method::cvode_bdf:
      return "cvode-bdf";
    case Method::arkode_erk:
      return "arkode-erk";
    case Method::dop853:
      return "dop853";
  }
  return "?";
}

struct Integrator::Impl {
  System& system;
  Options options;
  int n;
  sundials::Context ctx;
  sundials::Vector y;
  sundials::Vector atol;
  sundials::Matrix matrix;
  sundials::LinearSolver linear_solver;
  SUNNonlinearSolver nonlinear_solver = nullptr;
  std::unique_ptr<sundials::IntegratorMemory> mem;
  std::exception_ptr pending;  // an exception caught inside a callback
  bool is_cvode;
  std::string last_error;    // SUNDIALS' own message, kept instead of printed
  Statistics before_reinit;  // CVodeReInit zeroes CVODE's counters
  double t_last = 0;         // time of the state in y

  static void error_handler(int /*code*/, const char* /*module*/, const char* function,
                            char* message, void* user) {
    auto* self = static_cast<Impl*>(user);
    self->last_error = std::string(function) + ": " + message;
  }

  Impl(System& s, const Options& o) : system(s), options(o), n(s.size()) {}
  ~Impl() {
    mem.reset();
    if (nonlinear_solver != nullptr) SUNNonlinSolFree(nonlinear_solver);
  }

  static int rhs_callback(sunrealtype t, N_Vector y, N_Vector y_dot, void* user) {
    auto* self = static_cast<Impl*>(user);
    // Once a callback has failed, every later one fails too: ARKODE's root search keeps
    // calling back after a fatal right-hand-side failure and would otherwise never stop.
    if (self->pending) return -1;
    try {
      return self->system.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(y_dot));
    } catch (...) {
      self->pending = std::current_exception();
      return -1;
    }
  }
  static int root_callback(sunrealtype t, N_Vector y, sunrealtype* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    if (self->pending) return -1;
    try {
      self->system.roots(t, N_VGetArrayPointer(y), g);
      return 0;
    } catch (...) {
      self->pending = std::current_exception();
      return -1;
    }
  }
  void rethrow_pending() {
    if (pending) {
      std::exception_ptr e = pending;
      pending = nullptr;
      std::rethrow_exception(e);
    }
  }
};

namespace {

// SUNDIALS 6.4 has no name-to-ID lookup for its tables; these are the embedded pairs
// worth choosing from for a smooth, mildly oscillatory problem.
ARKODE_ERKTableID erk_table_id(const std::string& name) {
  static const std::pair<const char*, ARKODE_ERKTableID> tables[] = {
      {"ARKODE_BOGACKI_SHAMPINE_4_2_3", ARKODE_BOGACKI_SHAMPINE_4_2_3},
      {"ARKODE_CASH_KARP_6_4_5", ARKODE_CASH_KARP_6_4_5},
      {"ARKODE_FEHLBERG_6_4_5", ARKODE_FEHLBERG_6_4_5},
      {"ARKODE_DORMAND_PRINCE_7_4_5", ARKODE_DORMAND_PRINCE_7_4_5},
      {"ARKODE_VERNER_8_5_6", ARKODE_VERNER_8_5_6},
      {"ARKODE_FEHLBERG_13_7_8", ARKODE_FEHLBERG_13_7_8},
  };
  for (const auto& [table_name, id] : tables) {
    if (name == table_name) return id;
  }
  throw std::invalid_argument("unknown ARKODE ERK table '" + name + "'");
}

// The *GetReturnFlagName functions return a malloc'ed string that the caller frees.
std::string flag_name(char* name) {
  std::string copy = name != nullptr ? name : "unknown flag";
  std::free(name);
  return copy;
}

}  // namespace

Integrator::Integrator(System& system, double t0, const std::vector<double>& y0,
                       const Options& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  Impl& m = *impl_;
  if (options.method == Method::dop853) {
    throw std::invalid_argument(
        "integrator dop853 is the arm simulator's own path (sim/fast_oracle.hpp); "
        "ode::Integrator runs cvode-adams, cvode-bdf or arkode-erk");
  }
  if (static_cast<int>(y0.size()) != m.n) {
    throw std::invalid_argument("initial state has " + std::to_string(y0.size()) +
                                " components, system has " + std::to_string(m.n));
  }
  if (options.absolute_tolerance.size() != 1 &&
      static_cast<int>(options.absolute_tolerance.size()) != m.n) {
    throw std::invalid_argument("absolute tolerance must have 1 or " + std::to_string(m.n) +
                                " components");
  }
  if (!(options.fixed_step_s >= 0) || !std::isfinite(options.fixed_step_s)) {
    throw std::invalid_argument("fixed_step_s = " + util::number_text(options.fixed_step_s) +
                                ": must be finite and >= 0");
  }
  if (options.fixed_step_s > 0 && options.method != Method::arkode_erk) {
    throw std::invalid_argument("fixed_step_s = " + util::number_text(options.fixed_step_s) +
                                ": a fixed step needs the arkode-erk method");
  }
  m.y = sundials::make_vector(m.n, m.ctx);
  m.atol = sundials::make_vector(m.n, m.ctx);
  // Fused operations (one pass for a linear combination instead of several) with
  // optimised kernels: at this size the per-step vector work, not the model, dominates.
  sundials::check(N_VEnableFusedOps_Serial(m.y.get(), SUNTRUE), "N_VEnableFusedOps_Serial");
  sundials::install_fast_serial_ops(m.y.get());
  std::memcpy(N_VGetArrayPointer(m.y.get()), y0.data(), sizeof(double) * m.n);
  double* atol = N_VGetArrayPointer(m.atol.get());
  for (int i = 0; i < m.n; ++i) {
    atol[i] = options.absolute_tolerance.size() == 1 ? options.absolute_tolerance[0]
                                                     : options.absolute_tolerance[i];
  }

  const int nroots = system.root_count();
  if (options.method == Method::arkode_erk) {
    m.is_cvode = false;
    void* mem = sundials::check_ptr(ERKStepCreate(&Impl::rhs_callback, t0, m.y.get(), m.ctx),
                                    "ERKStepCreate");
    m.mem = std::make_unique<sundials::IntegratorMemory>(mem, &ERKStepFree);
    sundials::check(ERKStepSetUserData(mem, &m), "ERKStepSetUserData");
    sundials::check(ERKStepSetErrHandlerFn(mem, &Impl::error_handler, &m),
                    "ERKStepSetErrHandlerFn");
    sundials::check(ERKStepSVtolerances(mem, options.relative_tolerance, m.atol.get()),
                    "ERKStepSVtolerances");
    sundials::check(ERKStepSetTableNum(mem, erk_table_id(options.erk_table)), "ERKStepSetTableNum");
    sundials::check(ERKStepSetMaxNumSteps(mem, options.max_steps), "ERKStepSetMaxNumSteps");
    if (options.fixed_step_s > 0) {
      sundials::check(ERKStepSetFixedStep(mem, options.fixed_step_s), "ERKStepSetFixedStep");
    }
    // ARKODE's default Hermite interpolant (degree 5) costs extra right-hand-side
    // evaluations at every output time; cubic Hermite needs only the step's end values
    // and slopes and is accurate to O(h⁴), ample for sampled output (measured: 46 000 ->
    // 30 000 evaluations with 1 ms output on the default task).
    sundials::check(ERKStepSetInterpolantDegree(mem, 3), "ERKStepSetInterpolantDegree");
    if (std::isfinite(options.stop_time_s)) {
      sundials::check(ERKStepSetStopTime(mem, options.stop_time_s), "ERKStepSetStopTime");
    }
    if (nroots > 0) {
      sundials::check(ERKStepRootInit(mem, nroots, &Impl::root_callback), "ERKStepRootInit");
    }
    return;
  }

  m.is_cvode = true;
  const bool adams = options.method == Method::cvode_adams;
  void* mem = sundials::check_ptr(CVodeCreate(adams ? CV_ADAMS : CV_BDF, m.ctx), "CVodeCreate");
  m.mem = std::make_unique<sundials::IntegratorMemory>(mem, &CVodeFree);
  sundials::check(CVodeInit(mem, &Impl::rhs_callback, t0, m.y.get()), "CVodeInit");
  sundials::check(CVodeSetUserData(mem, &m), "CVodeSetUserData");
  sundials::check(CVodeSetErrHandlerFn(mem, &Impl::error_handler, &m), "CVodeSetErrHandlerFn");
  sundials::check(CVodeSVtolerances(mem, options.relative_tolerance, m.atol.get()),
                  "CVodeSVtolerances");
  sundials::check(CVodeSetMaxNumSteps(mem, options.max_steps), "CVodeSetMaxNumSteps");
  if (std::isfinite(options.stop_time_s)) {
    sundials::check(CVodeSetStopTime(mem, options.stop_time_s), "CVodeSetStopTime");
  }
  if (adams) {
    m.nonlinear_solver = sundials::check_ptr(SUNNonlinSol_FixedPoint(m.y.get(), 0, m.ctx),
                                             "SUNNonlinSol_FixedPoint");
    sundials::check(CVodeSetNonlinearSolver(mem, m.nonlinear_solver), "CVodeSetNonlinearSolver");
  } else {
    m.matrix.reset(sundials::check_ptr(SUNDenseMatrix(m.n, m.n, m.ctx), "SUNDenseMatrix"));
    m.linear_solver.reset(
        sundials::check_ptr(SUNLinSol_Dense(m.y.get(), m.matrix.get(), m.ctx), "SUNLinSol_Dense"));
    sundials::check(CVodeSetLinearSolver(mem, m.linear_solver.get(), m.matrix.get()),
                    "CVodeSetLinearSolver");
  }
  if (nroots > 0) {
    sundials::check(CVodeRootInit(mem, nroots, &Impl::root_callback), "CVodeRootInit");
  }
}

Integrator::~Integrator() = default;

StepResult Integrator::advance(double t_out) {
  Impl& m = *impl_;
  StepResult result;
  double t = 0;
  int flag;
  if (m.is_cvode) {
    flag = CVode(m.mem->get(), t_out, m.y.get(), &t, CV_NORMAL);
  } else {
    flag = ERKStepEvolve(m.mem->get(), t_out, m.y.get(), &t, ARK_NORMAL);
  }
  m.rethrow_pending();
  result.t = t;
  m.t_last = t;
  if (flag == CV_ROOT_RETURN || flag == ARK_ROOT_RETURN) {
    result.outcome = Outcome::root;
    result.roots_found.assign(m.system.root_count(), 0);
    if (m.is_cvode) {
      CVodeGetRootInfo(m.mem->get(), result.roots_found.data());
    } else {
      ERKStepGetRootInfo(m.mem->get(), result.roots_found.data());
    }
  } else if (flag < 0) {
    result.outcome = Outcome::failure;
    result.message = m.is_cvode ? "CVODE: " + flag_name(CVodeGetReturnFlagName(flag))
                                : "ARKODE: " + flag_name(ERKStepGetReturnFlagName(flag));
    if (!m.last_error.empty()) result.message += ", " + m.last_error;
  }
  return result;
}

void Integrator::restart_after_discontinuity() {
  Impl& m = *impl_;
  if (!m.is_cvode) return;  // a one-step method carries no history across the switch
  // CVODE's multistep history spans the discontinuity: restart it (at order 1) from the
  // state at the switching time. CVodeReInit zeroes the counters, so keep them.
  const Statistics so_far = statistics();
  sundials::check(CVodeReInit(m.mem->get(), m.t_last, m.y.get()), "CVodeReInit");
  if (std::isfinite(m.options.stop_time_s)) {
    sundials::check(CVodeSetStopTime(m.mem->get(), m.options.stop_time_s), "CVodeSetStopTime");
  }
  m.before_reinit = so_far;
}

const double* Integrator::state() const {
  return N_VGetArrayPointer(impl_->y.get());
}

Statistics Integrator::statistics() const {
  Statistics s;
  long steps = 0, nfe = 0;
  if (impl_->is_cvode) {
    CVodeGetNumSteps(impl_->mem->get(), &steps);
    CVodeGetNumRhsEvals(impl_->mem->get(), &nfe);
  } else {
    ERKStepGetNumSteps(impl_->mem->get(), &steps);
    ERKStepGetNumRhsEvals(impl_->mem->get(), &nfe);
  }
  s.steps = impl_->before_reinit.steps + steps;
  s.rhs_evaluations = impl_->before_reinit.rhs_evaluations + nfe;
  return s;
}

}  // namespace flextune::ode
