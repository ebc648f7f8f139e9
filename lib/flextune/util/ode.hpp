// A small ODE-integration layer over SUNDIALS (CVODES and ARKODE's ERKStep), shared by
// the arm simulator and the adaptive-PID simulator. The system is a C++ object; no
// exception ever crosses a SUNDIALS callback: the callbacks catch, store and return -1,
// and Integrator rethrows after the C call returns (as NLopt does around its callbacks).
#pragma once

#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace flextune::ode {

/// The right-hand side ẏ = f(t, y) and optional root functions g(t, y).
class System {
 public:
  virtual ~System() = default;
  virtual int size() const = 0;
  /// Returns 0 on success, > 0 for a recoverable error (the solver retries with a smaller
  /// step), < 0 for a fatal one.
  virtual int rhs(double t, const double* y, double* y_dot) = 0;
  virtual int root_count() const { return 0; }
  virtual void roots(double /*t*/, const double* /*y*/, double* /*g*/) {}
};

enum class Method {
  cvode_adams,  ///< CVODES, variable-order Adams–Moulton with fixed-point iteration
  cvode_bdf,    ///< CVODES, BDF with Newton iteration and a dense direct linear solver
  arkode_erk,   ///< ARKODE ERKStep, an explicit embedded Runge–Kutta pair (see erk_table)
  /// Dormand–Prince 8(5,3) over fixed-size arrays (util/dop853.hpp): the arm simulator's
  /// own path for its built-in laws (sim/fast_oracle.hpp). Integrator below refuses it.
  dop853,
};

/// Parses "cvode-adams", "cvode-bdf", "arkode-erk", "dop853"; throws std::invalid_argument
/// otherwise.
Method parse_method(const std::string& name);
std::string method_name(Method method);

struct Options {
  Method method = Method::arkode_erk;
  /// ARKODE ERK table by its SUNDIALS name, e.g. "ARKODE_VERNER_8_5_6".
  std::string erk_table = "ARKODE_CASH_KARP_6_4_5";
  double relative_tolerance = 1e-8;
  /// One value for every component, or one per component.
  std::vector<double> absolute_tolerance = {1e-10};
  long max_steps = 500000;
  /// > 0: ARKODE ERK takes steps of exactly this size (s) without error control, so a
  /// method's order of convergence can be measured; 0: adaptive steps (the tolerances).
  double fixed_step_s = 0.0;
  /// Finite: no step goes beyond this time, so the state there is the method's own, not
  /// interpolated back from a step that overshot it (the criterion at t_final is weighted
  /// by e^t_final and interpolation error there is amplified).
  double stop_time_s = std::numeric_limits<double>::infinity();
};

struct Statistics {
  long steps = 0;
  long rhs_evaluations = 0;
};

enum class Outcome { reached, root, failure };

struct StepResult {
  Outcome outcome = Outcome::reached;
  double t = 0;
  std::vector<int> roots_found;  ///< per root function: 0, or ±1 with the crossing direction
  std::string message;           ///< why, on failure
};

class Integrator {
 public:
  Integrator(System& system, double t0, const std::vector<double>& y0, const Options& options);
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// Integrates to t_out (or to the first root before it); the state is then in state().
  StepResult advance(double t_out);
  /// Call after advance() stopped at a root where the right-hand side is discontinuous:
  /// CVODE restarts its multistep history from there; ARKODE's one-step methods need
  /// nothing (a reset would replace the exact state by its interpolant).
  void restart_after_discontinuity();
  const double* state() const;
  Statistics statistics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flextune::ode
