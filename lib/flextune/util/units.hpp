// Angles: the library works in radians; files, options and reports speak degrees.
#pragma once

namespace flextune::util {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kDegPerRad = 180.0 / kPi;

inline constexpr double deg_to_rad(double deg) {
  return deg * kRadPerDeg;
}
inline constexpr double rad_to_deg(double rad) {
  return rad * kDegPerRad;
}

}  // namespace flextune::util
