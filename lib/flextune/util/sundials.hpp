// RAII owners for the SUNDIALS objects flextune uses, and return-code checking.
// Shared by the arm simulator (sim) and the adaptive-PID simulator (adaptive), so
// every C resource is released on every path, including exceptions thrown by
// flextune code between SUNDIALS calls (never through them).
#pragma once

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace flextune::sundials {

/// Throws std::runtime_error naming the SUNDIALS function when `retval` < 0.
/// Used for set-up calls, whose failure is a programming or resource error;
/// failures while integrating are turned into results, not exceptions.
inline void check(int retval, const char* function) {
  if (retval < 0) {
    throw std::runtime_error(std::string("SUNDIALS ") + function + " failed with code " +
                             std::to_string(retval));
  }
}

/// Throws when a SUNDIALS constructor returned null.
template <class T>
T* check_ptr(T* p, const char* function) {
  if (p == nullptr)
    throw std::runtime_error(std::string("SUNDIALS ") + function + " returned null");
  return p;
}

class Context {
 public:
  Context() { check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create"); }
  ~Context() { SUNContext_Free(&ctx_); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  operator SUNContext() const { return ctx_; }

 private:
  SUNContext ctx_ = nullptr;
};

struct VectorDeleter {
  void operator()(_generic_N_Vector* v) const { N_VDestroy(v); }
};
using Vector = std::unique_ptr<_generic_N_Vector, VectorDeleter>;

inline Vector make_vector(sunindextype length, SUNContext ctx) {
  return Vector(check_ptr(N_VNew_Serial(length, ctx), "N_VNew_Serial"));
}

struct MatrixDeleter {
  void operator()(_generic_SUNMatrix* m) const { SUNMatDestroy(m); }
};
using Matrix = std::unique_ptr<_generic_SUNMatrix, MatrixDeleter>;

struct LinearSolverDeleter {
  void operator()(_generic_SUNLinearSolver* s) const { SUNLinSolFree(s); }
};
using LinearSolver = std::unique_ptr<_generic_SUNLinearSolver, LinearSolverDeleter>;

/// Owner of an integrator's memory block (CVODE's or ARKODE's), freed by `free_fn`.
class IntegratorMemory {
 public:
  using FreeFn = void (*)(void**);
  IntegratorMemory(void* mem, FreeFn free_fn) : mem_(mem), free_fn_(free_fn) {}
  ~IntegratorMemory() {
    if (mem_ != nullptr) free_fn_(&mem_);
  }
  IntegratorMemory(const IntegratorMemory&) = delete;
  IntegratorMemory& operator=(const IntegratorMemory&) = delete;
  void* get() const { return mem_; }

 private:
  void* mem_;
  FreeFn free_fn_;
};

}  // namespace flextune::sundials
