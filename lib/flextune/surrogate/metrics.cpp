#include <flextune/surrogate/metrics.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace flextune::surrogate {

namespace {

void check_sizes(const std::vector<double>& y, const std::vector<double>& y_hat,
                 std::size_t min_size, const char* what) {
  if (y.size() != y_hat.size()) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(y.size()) +
                                " targets but " + std::to_string(y_hat.size()) + " predictions");
  }
  if (y.size() < min_size) {
    throw std::invalid_argument(std::string(what) + ": needs at least " + std::to_string(min_size) +
                                " values, got " + std::to_string(y.size()));
  }
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

double nmse(const std::vector<double>& y, const std::vector<double>& y_hat) {
  check_sizes(y, y_hat, 1, "NMSE");
  const double m = mean(y);
  double num = 0, den = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    num += (y[i] - y_hat[i]) * (y[i] - y_hat[i]);
    den += (y[i] - m) * (y[i] - m);
  }
  if (!(den > 0)) throw std::invalid_argument("NMSE: the targets are constant");
  return num / den;
}

double pearson_r(const std::vector<double>& y, const std::vector<double>& y_hat) {
  check_sizes(y, y_hat, 2, "Pearson r");
  const double my = mean(y), mh = mean(y_hat);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    sxy += (y[i] - my) * (y_hat[i] - mh);
    sxx += (y[i] - my) * (y[i] - my);
    syy += (y_hat[i] - mh) * (y_hat[i] - mh);
  }
  if (!(sxx > 0) || !(syy > 0)) throw std::invalid_argument("Pearson r: a constant series");
  return sxy / std::sqrt(sxx * syy);
}

}  // namespace flextune::surrogate
