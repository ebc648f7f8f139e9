#include <flextune/plant/mode_shapes.hpp>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace flextune::plant {
namespace {

constexpr std::array<double, kMaxModes> kBeta = {1.8751040687, 4.6940911330, 7.8547574382,
                                                 10.9955407349, 14.1371683910};

void check_mode(int mode) {
  if (mode < 1 || mode > kMaxModes) {
    throw std::invalid_argument("mode index " + std::to_string(mode) + " outside 1.." +
                                std::to_string(kMaxModes));
  }
}

}  // namespace

double beta(int mode) {
  check_mode(mode);
  return kBeta[mode - 1];
}

double sigma(int mode) {
  const double b = beta(mode);
  return (std::cosh(b) + std::cos(b)) / (std::sinh(b) + std::sin(b));
}

double phi(int mode, double xi, int derivative) {
  const double b = beta(mode);
  const double s = sigma(mode);
  const double z = b * xi;
  // cosh z − σ sinh z loses digits for the high modes (σ → 1, cosh z ~ 1e6 at mode 5),
  // so it is written as e^{-z}(1+σ)/2 + e^{z}(1−σ)/2, which has no cancellation.
  const double ep = std::exp(z), em = std::exp(-z);
  const double ch_minus_s_sh = 0.5 * (ep * (1.0 - s) + em * (1.0 + s));  // cosh − σ sinh
  const double sh_minus_s_ch = 0.5 * (ep * (1.0 - s) - em * (1.0 + s));  // sinh − σ cosh
  const double c = std::cos(z), sn = std::sin(z);
  switch (derivative) {
    case 0:
      return ch_minus_s_sh - c + s * sn;
    case 1:
      return b * (sh_minus_s_ch + sn + s * c);
    case 2:
      return b * b * (ch_minus_s_sh + c - s * sn);
    case 3:
      return b * b * b * (sh_minus_s_ch - sn - s * c);
    default:
      throw std::invalid_argument("phi derivative order " + std::to_string(derivative) +
                                  " outside 0..3");
  }
}

double first_moment(int mode) {
  const double b = beta(mode);
  return 2.0 / (b * b);
}

}  // namespace flextune::plant
