// The hand-written serial N_Vector kernels (util/fast_nvector) against SUNDIALS's own
// serial implementation: every installed operation, called through the vector's ops table
// as the integrators call it, on seeded random data (also with aliased arguments, as the
// integrators pass them), gives the reference result to rounding.
#include <flextune/util/fast_nvector.hpp>

#include "check.hpp"

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

constexpr double kEps = 2.220446049250313e-16;

// Element-wise results: the same arithmetic per element, so equal to a few ulps.
void check_same(N_Vector fast, N_Vector ref, const char* op) {
  const sunindextype n = N_VGetLength_Serial(ref);
  const double *f = N_VGetArrayPointer_Serial(fast), *r = N_VGetArrayPointer_Serial(ref);
  int bad = 0;
  for (sunindextype i = 0; i < n; ++i) {
    if (!flextune_test::near(f[i], r[i], 4 * kEps, 0)) ++bad;
  }
  if (bad) std::fprintf(stderr, "%s: %d of %ld elements differ\n", op, bad, static_cast<long>(n));
  CHECK(bad == 0);
}

}  // namespace

int main(int argc, char** argv) {
  const unsigned seed = argc > 1 ? static_cast<unsigned>(std::strtoul(argv[1], nullptr, 10)) : 7U;
  std::printf("seed %u\n", seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);

  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0) return 1;
  for (const sunindextype n : {1, 7, 13, 1000}) {
    N_Vector tmpl = N_VNew_Serial(n, ctx);
    flextune::sundials::install_fast_serial_ops(tmpl);
    // Vectors cloned from the template carry the fast ops; the reference vectors are
    // plain serial vectors and are operated on with the *_Serial functions.
    auto fast = [&] { return N_VClone(tmpl); };
    auto ref = [&] { return N_VNew_Serial(n, ctx); };
    auto fill = [&](N_Vector a, N_Vector b, bool positive) {
      double *pa = N_VGetArrayPointer_Serial(a), *pb = N_VGetArrayPointer_Serial(b);
      for (sunindextype i = 0; i < n; ++i) {
        double v = uniform(rng);
        if (positive) v = std::fabs(v) + 0.1;
        pa[i] = pb[i] = v;
      }
    };
    N_Vector fx = fast(), fy = fast(), fz = fast(), fw = fast();
    N_Vector rx = ref(), ry = ref(), rz = ref(), rw = ref();
    fill(fx, rx, false);
    fill(fy, ry, false);
    fill(fw, rw, true);

    // Linear sum, with SUNDIALS's special cases (a or b = ±1) and in place (z = y).
    for (const auto& [a, b] : std::vector<std::pair<double, double>>{
             {0.3, -1.7}, {1.0, 1.0}, {1.0, -1.0}, {-1.0, 1.0}, {2.5, 1.0}, {1.0, 0.4}}) {
      N_VLinearSum(a, fx, b, fy, fz);
      N_VLinearSum_Serial(a, rx, b, ry, rz);
      check_same(fz, rz, "linear sum");
    }
    N_Vector fy2 = N_VClone(fy), ry2 = N_VClone(ry);
    N_VScale_Serial(1.0, fy, fy2);
    N_VScale_Serial(1.0, ry, ry2);
    N_VLinearSum(0.7, fx, 1.3, fy2, fy2);
    N_VLinearSum_Serial(0.7, rx, 1.3, ry2, ry2);
    check_same(fy2, ry2, "linear sum in place");

    N_VConst(-3.25, fz);
    N_VConst_Serial(-3.25, rz);
    check_same(fz, rz, "const");
    N_VProd(fx, fy, fz);
    N_VProd_Serial(rx, ry, rz);
    check_same(fz, rz, "prod");
    N_VDiv(fx, fw, fz);
    N_VDiv_Serial(rx, rw, rz);
    check_same(fz, rz, "div");
    for (const double c : {0.37, 1.0, -1.0}) {
      N_VScale(c, fx, fz);
      N_VScale_Serial(c, rx, rz);
      check_same(fz, rz, "scale");
    }
    N_VAbs(fx, fz);
    N_VAbs_Serial(rx, rz);
    check_same(fz, rz, "abs");
    N_VInv(fw, fz);
    N_VInv_Serial(rw, rz);
    check_same(fz, rz, "inv");
    N_VAddConst(fx, 0.125, fz);
    N_VAddConst_Serial(rx, 0.125, rz);
    check_same(fz, rz, "add const");
    N_VCompare(0.5, fx, fz);
    N_VCompare_Serial(0.5, rx, rz);
    check_same(fz, rz, "compare");

    // Reductions: the same summation order, so equal to rounding.
    const double tol = 8 * kEps;
    CHECK_NEAR(N_VDotProd(fx, fy), N_VDotProd_Serial(rx, ry), tol, 1e-300);
    CHECK_NEAR(N_VMaxNorm(fx), N_VMaxNorm_Serial(rx), 0, 0);
    CHECK_NEAR(N_VWrmsNorm(fx, fw), N_VWrmsNorm_Serial(rx, rw), tol, 0);
    CHECK_NEAR(N_VWSqrSumLocal(fx, fw), N_VWSqrSumLocal_Serial(rx, rw), tol, 0);
    CHECK_NEAR(N_VMin(fx), N_VMin_Serial(rx), 0, 0);
    // wrms by its definition, sqrt(Σ(x w)²/n), summed here in long double.
    {
      const double *x = N_VGetArrayPointer_Serial(rx), *w = N_VGetArrayPointer_Serial(rw);
      long double s = 0;
      for (sunindextype i = 0; i < n; ++i)
        s += static_cast<long double>(x[i] * w[i]) * (x[i] * w[i]);
      CHECK_NEAR(N_VWrmsNorm(fx, fw), std::sqrt(static_cast<double>(s / n)), 1e-14, 0);
    }

    // Fused operations: linear combination (z distinct, z = X[0] with c0 = 1 and c0 ≠ 1),
    // scale-add-multi and dot-prod-multi.
    {
      N_Vector fX[3] = {fx, fy, fw}, rX[3] = {rx, ry, rw};
      double c[3] = {0.6, -1.1, 2.2};
      for (int nvec = 1; nvec <= 3; ++nvec) {
        N_VLinearCombination(nvec, c, fX, fz);
        N_VLinearCombination_Serial(nvec, c, rX, rz);
        check_same(fz, rz, "linear combination");
      }
      for (const double c0 : {1.0, 0.45}) {
        N_Vector fa = N_VClone(fx), ra = N_VClone(rx);
        N_VScale_Serial(1.0, fx, fa);
        N_VScale_Serial(1.0, rx, ra);
        N_Vector fA[3] = {fa, fy, fw}, rA[3] = {ra, ry, rw};
        double cc[3] = {c0, -0.3, 0.9};
        N_VLinearCombination(3, cc, fA, fa);
        N_VLinearCombination_Serial(3, cc, rA, ra);
        check_same(fa, ra, "linear combination in place");
        N_VDestroy(fa);
        N_VDestroy(ra);
      }
      N_Vector fZ[2] = {fz, N_VClone(fz)}, rZ[2] = {rz, N_VClone(rz)};
      N_Vector fY[2] = {fy, fw}, rY[2] = {ry, rw};
      double a[2] = {0.8, -2.0};
      N_VScaleAddMulti(2, a, fx, fY, fZ);
      N_VScaleAddMulti_Serial(2, a, rx, rY, rZ);
      check_same(fZ[0], rZ[0], "scale add multi");
      check_same(fZ[1], rZ[1], "scale add multi");
      N_VDestroy(fZ[1]);
      N_VDestroy(rZ[1]);
      double fd[3], rd[3];
      N_VDotProdMulti(3, fx, fX, fd);
      N_VDotProdMulti_Serial(3, rx, rX, rd);
      for (int j = 0; j < 3; ++j) CHECK_NEAR(fd[j], rd[j], tol, 1e-300);
    }
    for (N_Vector v : {fx, fy, fz, fw, rx, ry, rz, rw, fy2, ry2, tmpl}) N_VDestroy(v);
  }
  SUNContext_Free(&ctx);
  return flextune_test::report();
}
