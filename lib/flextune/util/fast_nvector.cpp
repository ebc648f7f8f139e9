#include <flextune/util/fast_nvector.hpp>

#include <nvector/nvector_serial.h>

#include <cmath>

namespace flextune::sundials {
namespace {

inline double* data(N_Vector v) {
  return NV_DATA_S(v);
}
inline sunindextype length(N_Vector v) {
  return NV_LENGTH_S(v);
}

void linear_sum(double a, N_Vector x, double b, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}

void constant(double c, N_Vector z) {
  double* zd = data(z);
  const sunindextype n = length(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c;
}

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

void div(N_Vector x, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

void scale(double c, N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c * xd[i];
}

void abs_value(N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]);
}

void inv(N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

void add_const(N_Vector x, double b, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

double wsqrsum(N_Vector x, N_Vector w) {
  const double *xd = data(x), *wd = data(w);
  const sunindextype n = length(x);
  double sum = 0;
  for (sunindextype i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

double wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(wsqrsum(x, w) / static_cast<double>(length(x)));
}

double max_norm(N_Vector x) {
  const double* xd = data(x);
  const sunindextype n = length(x);
  double m = 0;
  for (sunindextype i = 0; i < n; ++i) m = std::fmax(m, std::fabs(xd[i]));
  return m;
}

double min_value(N_Vector x) {
  const double* xd = data(x);
  const sunindextype n = length(x);
  double m = xd[0];
  for (sunindextype i = 1; i < n; ++i) m = std::fmin(m, xd[i]);
  return m;
}

double dot(N_Vector x, N_Vector y) {
  const double *xd = data(x), *yd = data(y);
  const sunindextype n = length(x);
  double s = 0;
  for (sunindextype i = 0; i < n; ++i) s += xd[i] * yd[i];
  return s;
}

void compare(double c, N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  const sunindextype n = length(x);
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]) >= c ? 1.0 : 0.0;
}

int linear_combination(int nvec, double* c, N_Vector* X, N_Vector z) {
  if (nvec < 1) return -1;
  const sunindextype n = length(z);
  double* zd = data(z);
  int first = 0;
  if (X[0] == z) {
    // z = c0 z + Σ c_j X_j: scale in place first (skipped when c0 == 1).
    if (c[0] != 1.0) {
      for (sunindextype i = 0; i < n; ++i) zd[i] *= c[0];
    }
    first = 1;
  } else {
    const double* xd = data(X[0]);
    for (sunindextype i = 0; i < n; ++i) zd[i] = c[0] * xd[i];
    first = 1;
  }
  for (int j = first; j < nvec; ++j) {
    const double* xd = data(X[j]);
    const double cj = c[j];
    for (sunindextype i = 0; i < n; ++i) zd[i] += cj * xd[i];
  }
  return 0;
}

int scale_add_multi(int nvec, double* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunindextype n = length(x);
  const double* xd = data(x);
  for (int j = 0; j < nvec; ++j) {
    const double* yd = data(Y[j]);
    double* zd = data(Z[j]);
    const double aj = a[j];
    for (sunindextype i = 0; i < n; ++i) zd[i] = aj * xd[i] + yd[i];
  }
  return 0;
}

int dot_prod_multi(int nvec, N_Vector x, N_Vector* Y, double* d) {
  for (int j = 0; j < nvec; ++j) d[j] = dot(x, Y[j]);
  return 0;
}

}  // namespace

void install_fast_serial_ops(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linear_sum;
  ops->nvconst = constant;
  ops->nvprod = prod;
  ops->nvdiv = div;
  ops->nvscale = scale;
  ops->nvabs = abs_value;
  ops->nvinv = inv;
  ops->nvaddconst = add_const;
  ops->nvdotprod = dot;
  ops->nvdotprodlocal = dot;
  ops->nvmaxnorm = max_norm;
  ops->nvmaxnormlocal = max_norm;
  ops->nvwrmsnorm = wrms_norm;
  ops->nvwsqrsumlocal = wsqrsum;
  ops->nvmin = min_value;
  ops->nvminlocal = min_value;
  ops->nvcompare = compare;
  ops->nvlinearcombination = linear_combination;
  ops->nvscaleaddmulti = scale_add_multi;
  ops->nvdotprodmulti = dot_prod_multi;
}

}  // namespace flextune::sundials
