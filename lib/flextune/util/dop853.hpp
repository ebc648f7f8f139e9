// Dormand–Prince 8(5,3): the explicit embedded Runge–Kutta pair of order 8 with a 5th-
// and a 3rd-order error estimate and a 7th-order dense output, over fixed-size arrays, for
// small systems where the integrator's bookkeeping costs more than the right-hand side.
//
// Coefficients copied digit for digit from E. Hairer's dop853.f (the code of Hairer,
// Nørsett & Wanner, "Solving Ordinary Differential Equations I", 2nd ed., Springer 1993,
// §II.10; https://www.unige.ch/~hairer/software.html), where they are given to 30
// digits; the error norm and step-size controller below are that code's (EXPO1 = 1/8,
// SAFE = 0.9, step ratio in [1/3, 6], no increase right after a rejection).
//
// Only the stepping arithmetic lives here; what to do with a step (switching functions,
// observation, stopping) is the caller's, see sim/fast_oracle.cpp.
#pragma once

#include <flextune/util/lanes.hpp>

#include <array>
#include <cmath>
#include <cstddef>

namespace flextune::ode::dop853 {

// Nodes.
inline constexpr double c2 = 0.526001519587677318785587544488e-01;
inline constexpr double c3 = 0.789002279381515978178381316732e-01;
inline constexpr double c4 = 0.118350341907227396726757197510e+00;
inline constexpr double c5 = 0.281649658092772603273242802490e+00;
inline constexpr double c6 = 0.333333333333333333333333333333e+00;
inline constexpr double c7 = 0.25e+00;
inline constexpr double c8 = 0.307692307692307692307692307692e+00;
inline constexpr double c9 = 0.651282051282051282051282051282e+00;
inline constexpr double c10 = 0.6e+00;
inline constexpr double c11 = 0.857142857142857142857142857142e+00;
inline constexpr double c14 = 0.1e+00;
inline constexpr double c15 = 0.2e+00;
inline constexpr double c16 = 0.777777777777777777777777777778e+00;

// 8th-order weights.
inline constexpr double b1 = 5.42937341165687622380535766363e-2;
inline constexpr double b6 = 4.45031289275240888144113950566e0;
inline constexpr double b7 = 1.89151789931450038304281599044e0;
inline constexpr double b8 = -5.8012039600105847814672114227e0;
inline constexpr double b9 = 3.1116436695781989440891606237e-1;
inline constexpr double b10 = -1.52160949662516078556178806805e-1;
inline constexpr double b11 = 2.01365400804030348374776537501e-1;
inline constexpr double b12 = 4.47106157277725905176885569043e-2;

// 3rd-order estimate (bhh) and 5th-order error weights (er).
inline constexpr double bhh1 = 0.244094488188976377952755905512e+00;
inline constexpr double bhh2 = 0.733846688281611857341361741547e+00;
inline constexpr double bhh3 = 0.220588235294117647058823529412e-01;
inline constexpr double er1 = 0.1312004499419488073250102996e-01;
inline constexpr double er6 = -0.1225156446376204440720569753e+01;
inline constexpr double er7 = -0.4957589496572501915214079952e+00;
inline constexpr double er8 = 0.1664377182454986536961530415e+01;
inline constexpr double er9 = -0.3503288487499736816886487290e+00;
inline constexpr double er10 = 0.3341791187130174790297318841e+00;
inline constexpr double er11 = 0.8192320648511571246570742613e-01;
inline constexpr double er12 = -0.2235530786388629525884427845e-01;

// Stage matrix.
inline constexpr double a21 = 5.26001519587677318785587544488e-2;
inline constexpr double a31 = 1.97250569845378994544595329183e-2;
inline constexpr double a32 = 5.91751709536136983633785987549e-2;
inline constexpr double a41 = 2.95875854768068491816892993775e-2;
inline constexpr double a43 = 8.87627564304205475450678981324e-2;
inline constexpr double a51 = 2.41365134159266685502369798665e-1;
inline constexpr double a53 = -8.84549479328286085344864962717e-1;
inline constexpr double a54 = 9.24834003261792003115737966543e-1;
inline constexpr double a61 = 3.7037037037037037037037037037e-2;
inline constexpr double a64 = 1.70828608729473871279604482173e-1;
inline constexpr double a65 = 1.25467687566822425016691814123e-1;
inline constexpr double a71 = 3.7109375e-2;
inline constexpr double a74 = 1.70252211019544039314978060272e-1;
inline constexpr double a75 = 6.02165389804559606850219397283e-2;
inline constexpr double a76 = -1.7578125e-2;
inline constexpr double a81 = 3.70920001185047927108779319836e-2;
inline constexpr double a84 = 1.70383925712239993810214054705e-1;
inline constexpr double a85 = 1.07262030446373284651809199168e-1;
inline constexpr double a86 = -1.53194377486244017527936158236e-2;
inline constexpr double a87 = 8.27378916381402288758473766002e-3;
inline constexpr double a91 = 6.24110958716075717114429577812e-1;
inline constexpr double a94 = -3.36089262944694129406857109825e0;
inline constexpr double a95 = -8.68219346841726006818189891453e-1;
inline constexpr double a96 = 2.75920996994467083049415600797e1;
inline constexpr double a97 = 2.01540675504778934086186788979e1;
inline constexpr double a98 = -4.34898841810699588477366255144e1;
inline constexpr double a101 = 4.77662536438264365890433908527e-1;
inline constexpr double a104 = -2.48811461997166764192642586468e0;
inline constexpr double a105 = -5.90290826836842996371446475743e-1;
inline constexpr double a106 = 2.12300514481811942347288949897e1;
inline constexpr double a107 = 1.52792336328824235832596922938e1;
inline constexpr double a108 = -3.32882109689848629194453265587e1;
inline constexpr double a109 = -2.03312017085086261358222928593e-2;
inline constexpr double a111 = -9.3714243008598732571704021658e-1;
inline constexpr double a114 = 5.18637242884406370830023853209e0;
inline constexpr double a115 = 1.09143734899672957818500254654e0;
inline constexpr double a116 = -8.14978701074692612513997267357e0;
inline constexpr double a117 = -1.85200656599969598641566180701e1;
inline constexpr double a118 = 2.27394870993505042818970056734e1;
inline constexpr double a119 = 2.49360555267965238987089396762e0;
inline constexpr double a1110 = -3.0467644718982195003823669022e0;
inline constexpr double a121 = 2.27331014751653820792359768449e0;
inline constexpr double a124 = -1.05344954667372501984066689879e1;
inline constexpr double a125 = -2.00087205822486249909675718444e0;
inline constexpr double a126 = -1.79589318631187989172765950534e1;
inline constexpr double a127 = 2.79488845294199600508499808837e1;
inline constexpr double a128 = -2.85899827713502369474065508674e0;
inline constexpr double a129 = -8.87285693353062954433549289258e0;
inline constexpr double a1210 = 1.23605671757943030647266201528e1;
inline constexpr double a1211 = 6.43392746015763530355970484046e-1;

// The three extra stages of the dense output.
inline constexpr double a141 = 5.61675022830479523392909219681e-2;
inline constexpr double a147 = 2.53500210216624811088794765333e-1;
inline constexpr double a148 = -2.46239037470802489917441475441e-1;
inline constexpr double a149 = -1.24191423263816360469010140626e-1;
inline constexpr double a1410 = 1.5329179827876569731206322685e-1;
inline constexpr double a1411 = 8.20105229563468988491666602057e-3;
inline constexpr double a1412 = 7.56789766054569976138603589584e-3;
inline constexpr double a1413 = -8.298e-3;
inline constexpr double a151 = 3.18346481635021405060768473261e-2;
inline constexpr double a156 = 2.83009096723667755288322961402e-2;
inline constexpr double a157 = 5.35419883074385676223797384372e-2;
inline constexpr double a158 = -5.49237485713909884646569340306e-2;
inline constexpr double a1511 = -1.08347328697249322858509316994e-4;
inline constexpr double a1512 = 3.82571090835658412954920192323e-4;
inline constexpr double a1513 = -3.40465008687404560802977114492e-4;
inline constexpr double a1514 = 1.41312443674632500278074618366e-1;
inline constexpr double a161 = -4.28896301583791923408573538692e-1;
inline constexpr double a166 = -4.69762141536116384314449447206e0;
inline constexpr double a167 = 7.68342119606259904184240953878e0;
inline constexpr double a168 = 4.06898981839711007970213554331e0;
inline constexpr double a169 = 3.56727187455281109270669543021e-1;
inline constexpr double a1613 = -1.39902416515901462129418009734e-3;
inline constexpr double a1614 = 2.9475147891527723389556272149e0;
inline constexpr double a1615 = -9.15095847217987001081870187138e0;

// Dense-output weights.
inline constexpr double d41 = -0.84289382761090128651353491142e+01;
inline constexpr double d46 = 0.56671495351937776962531783590e+00;
inline constexpr double d47 = -0.30689499459498916912797304727e+01;
inline constexpr double d48 = 0.23846676565120698287728149680e+01;
inline constexpr double d49 = 0.21170345824450282767155149946e+01;
inline constexpr double d410 = -0.87139158377797299206789907490e+00;
inline constexpr double d411 = 0.22404374302607882758541771650e+01;
inline constexpr double d412 = 0.63157877876946881815570249290e+00;
inline constexpr double d413 = -0.88990336451333310820698117400e-01;
inline constexpr double d414 = 0.18148505520854727256656404962e+02;
inline constexpr double d415 = -0.91946323924783554000451984436e+01;
inline constexpr double d416 = -0.44360363875948939664310572000e+01;
inline constexpr double d51 = 0.10427508642579134603413151009e+02;
inline constexpr double d56 = 0.24228349177525818288430175319e+03;
inline constexpr double d57 = 0.16520045171727028198505394887e+03;
inline constexpr double d58 = -0.37454675472269020279518312152e+03;
inline constexpr double d59 = -0.22113666853125306036270938578e+02;
inline constexpr double d510 = 0.77334326684722638389603898808e+01;
inline constexpr double d511 = -0.30674084731089398182061213626e+02;
inline constexpr double d512 = -0.93321305264302278729567221706e+01;
inline constexpr double d513 = 0.15697238121770843886131091075e+02;
inline constexpr double d514 = -0.31139403219565177677282850411e+02;
inline constexpr double d515 = -0.93529243588444783865713862664e+01;
inline constexpr double d516 = 0.35816841486394083752465898540e+02;
inline constexpr double d61 = 0.19985053242002433820987653617e+02;
inline constexpr double d66 = -0.38703730874935176555105901742e+03;
inline constexpr double d67 = -0.18917813819516756882830838328e+03;
inline constexpr double d68 = 0.52780815920542364900561016686e+03;
inline constexpr double d69 = -0.11573902539959630126141871134e+02;
inline constexpr double d610 = 0.68812326946963000169666922661e+01;
inline constexpr double d611 = -0.10006050966910838403183860980e+01;
inline constexpr double d612 = 0.77771377980534432092869265740e+00;
inline constexpr double d613 = -0.27782057523535084065932004339e+01;
inline constexpr double d614 = -0.60196695231264120758267380846e+02;
inline constexpr double d615 = 0.84320405506677161018159903784e+02;
inline constexpr double d616 = 0.11992291136182789328035130030e+02;
inline constexpr double d71 = -0.25693933462703749003312586129e+02;
inline constexpr double d76 = -0.15418974869023643374053993627e+03;
inline constexpr double d77 = -0.23152937917604549567536039109e+03;
inline constexpr double d78 = 0.35763911791061412378285349910e+03;
inline constexpr double d79 = 0.93405324183624310003907691704e+02;
inline constexpr double d710 = -0.37458323136451633156875139351e+02;
inline constexpr double d711 = 0.10409964950896230045147246184e+03;
inline constexpr double d712 = 0.29840293426660503123344363579e+02;
inline constexpr double d713 = -0.43533456590011143754432175058e+02;
inline constexpr double d714 = 0.96324553959188282948394950600e+02;
inline constexpr double d715 = -0.39177261675615439165231486172e+02;
inline constexpr double d716 = -0.14972683625798562581422125276e+03;

template <std::size_t S>
using Vec = std::array<double, S>;

// The stepping arithmetic is templated on the element type T: a double (one system) or a
// pack of doubles (util/lanes.hpp: one system per lane, each with its own t and h). The
// same expressions then give every lane the bits of the scalar code.

/// Stage derivatives of one step. k[0] = f(t, y) on entry (first same as last: the
/// previous step's k[12]); step() fills k[1..11], the caller k[12] = f(t + h, y_new), and
/// dense() k[13..15].
template <std::size_t S, class T = double>
struct Stages {
  std::array<T, S> k[16];
};

/// The 7th-order interpolant of one step: y(t + θh) = r0 + θ(r1 + θ'(r2 + θ(r3 + θ'(r4 +
/// θ(r5 + θ'(r6 + θ r7)))))), θ' = 1 − θ (dop853.f's CONTD8).
template <std::size_t S>
struct Dense {
  double t0 = 0, h = 0;
  Vec<S> r[8];
  /// Components [begin, end) of y(t) (the others left as they are): locating a crossing
  /// of δ needs only q (2 of N = 2's 7 components); the same bits as computing them all.
  void at(double t, Vec<S>& y, std::size_t begin = 0, std::size_t end = S) const {
    const double s = (t - t0) / h, s1 = 1.0 - s;
    for (std::size_t i = begin; i < end; ++i) {
      const double conpar = r[4][i] + s * (r[5][i] + s1 * (r[6][i] + s * r[7][i]));
      y[i] = r[0][i] + s * (r[1][i] + s1 * (r[2][i] + s * (r[3][i] + s1 * conpar)));
    }
  }
};

/// Evaluations of f in one step().
inline constexpr long kStepEvaluations = 11;

/// One step from (t, y) of size h: 11 evaluations f(t, y, y_dot). Writes the 8th-order
/// solution to y_new and the two error estimates (per unit h) to err5 and err3.
template <std::size_t S, class F, class T>
[[gnu::always_inline]] inline void step(F& f, const T& t, const T& h, const std::array<T, S>& y,
                                        Stages<S, T>& st, std::array<T, S>& y_new,
                                        std::array<T, S>& err5, std::array<T, S>& err3) {
  std::array<T, S>* k = st.k;
  std::array<T, S> z;
  for (std::size_t i = 0; i < S; ++i) z[i] = y[i] + h * a21 * k[0][i];
  f(t + c2 * h, z, k[1]);
  for (std::size_t i = 0; i < S; ++i) z[i] = y[i] + h * (a31 * k[0][i] + a32 * k[1][i]);
  f(t + c3 * h, z, k[2]);
  for (std::size_t i = 0; i < S; ++i) z[i] = y[i] + h * (a41 * k[0][i] + a43 * k[2][i]);
  f(t + c4 * h, z, k[3]);
  for (std::size_t i = 0; i < S; ++i)
    z[i] = y[i] + h * (a51 * k[0][i] + a53 * k[2][i] + a54 * k[3][i]);
  f(t + c5 * h, z, k[4]);
  for (std::size_t i = 0; i < S; ++i)
    z[i] = y[i] + h * (a61 * k[0][i] + a64 * k[3][i] + a65 * k[4][i]);
  f(t + c6 * h, z, k[5]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a71 * k[0][i] + a74 * k[3][i] + a75 * k[4][i] + a76 * k[5][i]);
  }
  f(t + c7 * h, z, k[6]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] =
        y[i] + h * (a81 * k[0][i] + a84 * k[3][i] + a85 * k[4][i] + a86 * k[5][i] + a87 * k[6][i]);
  }
  f(t + c8 * h, z, k[7]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a91 * k[0][i] + a94 * k[3][i] + a95 * k[4][i] + a96 * k[5][i] +
                       a97 * k[6][i] + a98 * k[7][i]);
  }
  f(t + c9 * h, z, k[8]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a101 * k[0][i] + a104 * k[3][i] + a105 * k[4][i] + a106 * k[5][i] +
                       a107 * k[6][i] + a108 * k[7][i] + a109 * k[8][i]);
  }
  f(t + c10 * h, z, k[9]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a111 * k[0][i] + a114 * k[3][i] + a115 * k[4][i] + a116 * k[5][i] +
                       a117 * k[6][i] + a118 * k[7][i] + a119 * k[8][i] + a1110 * k[9][i]);
  }
  f(t + c11 * h, z, k[10]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] +
           h * (a121 * k[0][i] + a124 * k[3][i] + a125 * k[4][i] + a126 * k[5][i] + a127 * k[6][i] +
                a128 * k[7][i] + a129 * k[8][i] + a1210 * k[9][i] + a1211 * k[10][i]);
  }
  f(t + h, z, k[11]);
  for (std::size_t i = 0; i < S; ++i) {
    const T slope = b1 * k[0][i] + b6 * k[5][i] + b7 * k[6][i] + b8 * k[7][i] + b9 * k[8][i] +
                    b10 * k[9][i] + b11 * k[10][i] + b12 * k[11][i];
    y_new[i] = y[i] + h * slope;
    err3[i] = slope - bhh1 * k[0][i] - bhh2 * k[8][i] - bhh3 * k[11][i];
    err5[i] = er1 * k[0][i] + er6 * k[5][i] + er7 * k[6][i] + er8 * k[7][i] + er9 * k[8][i] +
              er10 * k[9][i] + er11 * k[10][i] + er12 * k[11][i];
  }
}

/// dop853.f's error measure over the first `m` components (the rest, quadratures, are
/// left out): ≤ 1 means the step is accepted. atol per component times atol_scale, one
/// rtol.
template <std::size_t S, class T>
[[gnu::always_inline]] inline T error_norm(const T& h, int m, const std::array<T, S>& y,
                                           const std::array<T, S>& y_new,
                                           const std::array<T, S>& err5,
                                           const std::array<T, S>& err3, const T* atol,
                                           const T& atol_scale, const T& rtol) {
  T e5{}, e3{};
  for (std::size_t i = 0; i < static_cast<std::size_t>(m); ++i) {
    const T sk =
        atol[i] * atol_scale + rtol * lanes::max_of(lanes::abs(y[i]), lanes::abs(y_new[i]));
    const T a = err5[i] / sk, b = err3[i] / sk;
    e5 += a * a;
    e3 += b * b;
  }
  T deno = e5 + 0.01 * e3;
  deno = lanes::select(deno <= 0.0, T{} + 1.0, deno);
  return lanes::abs(h) * e5 / lanes::sqrt(static_cast<double>(m) * deno);
}

/// dop853.f's step-size controller (its BETA > 0: Gustafsson's PI form, which it
/// recommends when steps are limited by stability rather than accuracy, as here: the
/// fastest mode's |λ|h sits near the stability boundary). Its powers err^−(1/8 − 0.2β) ·
/// err_old^β are taken as exp of a sum of logs, by util/lanes.hpp's polynomials (the C
/// library's pow cost more than a batch step's arithmetic; ~1e-12 relative from pow's).
template <class T = double>
struct Controller {
  double beta = 0.0;
  T err_old = T{} + 1e-4;
  /// Factor for the next step after an accepted step with error `err` (≤ 1), in [1/3, 6];
  /// at most 1 right after a rejection.
  template <class B>
  [[gnu::always_inline]] T accepted(const T& err, const B& after_rejection) {
    const auto positive = err > 0.0;
    const T x = lanes::select(positive, err, T{} + 1.0);
    T factor = 0.9 * lanes::fast_exp(-(0.125 - 0.2 * beta) * lanes::fast_log(x) +
                                     beta * lanes::fast_log(err_old));
    factor = lanes::select(factor < 1.0 / 3.0, T{} + 1.0 / 3.0,
                           lanes::select(factor > 6.0, T{} + 6.0, factor));
    factor = lanes::select(positive, factor, T{} + 6.0);
    err_old = lanes::select(err > 1e-4, err, T{} + 1e-4);
    return lanes::select(after_rejection & (factor > 1.0), T{} + 1.0, factor);
  }
  /// Factor for the retry after a rejected step (err > 1, or NaN: 1/3).
  [[gnu::always_inline]] static T rejected(const T& err) {
    const auto over = err > 1.0;
    const T x = lanes::select(over, err, T{} + 1.0);
    T factor = 0.9 * lanes::fast_exp(-0.125 * lanes::fast_log(x));
    factor = lanes::select(factor < 1.0 / 3.0, T{} + 1.0 / 3.0,
                           lanes::select(factor > 1.0, T{} + 1.0, factor));
    return lanes::select(over, factor, T{} + 1.0 / 3.0);
  }
};

/// The interpolant of a step, after step() and k[12] = f(t + h, y_new): 3 evaluations.
/// Its coefficients for the components [begin, end) only (the stages need them all): the
/// batch oracle locates a crossing of δ on 2 of N = 2's 7, the same bits.
template <std::size_t S, class F>
void dense(F& f, double t, double h, const Vec<S>& y, const Vec<S>& y_new, Stages<S>& st,
           Dense<S>& d, std::size_t begin = 0, std::size_t end = S) {
  Vec<S>* k = st.k;
  Vec<S> z;
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a141 * k[0][i] + a147 * k[6][i] + a148 * k[7][i] + a149 * k[8][i] +
                       a1410 * k[9][i] + a1411 * k[10][i] + a1412 * k[11][i] + a1413 * k[12][i]);
  }
  f(t + c14 * h, z, k[13]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a151 * k[0][i] + a156 * k[5][i] + a157 * k[6][i] + a158 * k[7][i] +
                       a1511 * k[10][i] + a1512 * k[11][i] + a1513 * k[12][i] + a1514 * k[13][i]);
  }
  f(t + c15 * h, z, k[14]);
  for (std::size_t i = 0; i < S; ++i) {
    z[i] = y[i] + h * (a161 * k[0][i] + a166 * k[5][i] + a167 * k[6][i] + a168 * k[7][i] +
                       a169 * k[8][i] + a1613 * k[12][i] + a1614 * k[13][i] + a1615 * k[14][i]);
  }
  f(t + c16 * h, z, k[15]);
  d.t0 = t;
  d.h = h;
  for (std::size_t i = begin; i < end; ++i) {
    const double diff = y_new[i] - y[i];
    const double bspl = h * k[0][i] - diff;
    d.r[0][i] = y[i];
    d.r[1][i] = diff;
    d.r[2][i] = bspl;
    d.r[3][i] = diff - h * k[12][i] - bspl;
    d.r[4][i] = h * (d41 * k[0][i] + d46 * k[5][i] + d47 * k[6][i] + d48 * k[7][i] + d49 * k[8][i] +
                     d410 * k[9][i] + d411 * k[10][i] + d412 * k[11][i] + d413 * k[12][i] +
                     d414 * k[13][i] + d415 * k[14][i] + d416 * k[15][i]);
    d.r[5][i] = h * (d51 * k[0][i] + d56 * k[5][i] + d57 * k[6][i] + d58 * k[7][i] + d59 * k[8][i] +
                     d510 * k[9][i] + d511 * k[10][i] + d512 * k[11][i] + d513 * k[12][i] +
                     d514 * k[13][i] + d515 * k[14][i] + d516 * k[15][i]);
    d.r[6][i] = h * (d61 * k[0][i] + d66 * k[5][i] + d67 * k[6][i] + d68 * k[7][i] + d69 * k[8][i] +
                     d610 * k[9][i] + d611 * k[10][i] + d612 * k[11][i] + d613 * k[12][i] +
                     d614 * k[13][i] + d615 * k[14][i] + d616 * k[15][i]);
    d.r[7][i] = h * (d71 * k[0][i] + d76 * k[5][i] + d77 * k[6][i] + d78 * k[7][i] + d79 * k[8][i] +
                     d710 * k[9][i] + d711 * k[10][i] + d712 * k[11][i] + d713 * k[12][i] +
                     d714 * k[13][i] + d715 * k[14][i] + d716 * k[15][i]);
  }
}

}  // namespace flextune::ode::dop853
