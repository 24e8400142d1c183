// Grid of the exact-bridge table (shared by the generator and the interpolation).
//   v = V/R*³ log-spaced on [1e-7, 2] (kNv nodes), u ∈ [0, 1] quadratic (kNu), θ ∈ [0°, 110°]
//   uniform (kNt), with u = 1 − √(1 − d/d_rupt(v, θ)) so that the square-root behaviour of
//   the stable branch at its fold (d → d_rupt) is smooth in u.
#pragma once
#include <cmath>
#include <numbers>

namespace wetpack::water::exact_bridge_grid {

inline constexpr int kNv = 36, kNu = 13, kNt = 23;
inline constexpr double kLogVMin = -16.11809565095832; // ln 1e-7
inline constexpr double kLogVMax = 0.6931471805599453; // ln 2
inline constexpr double kThetaMaxDeg = 110.0;

inline double log_volume(int i) {
  return kLogVMin + (kLogVMax - kLogVMin) * i / (kNv - 1);
}
inline double volume(int i) {
  return std::exp(log_volume(i));
}
/// u nodes cluster near contact (u_i = (i/(kNu−1))²): at small volumes the force falls over
/// gaps of order √(V/R), far below the rupture gap (of order V^(1/3)).
inline double u(int i) {
  const double x = static_cast<double>(i) / (kNu - 1);
  return x * x;
}
/// Grid coordinate of u (inverse of u(i)) and its derivative.
inline double u_index(double u) {
  return (kNu - 1) * std::sqrt(u);
}
inline double theta(int i) {
  return kThetaMaxDeg * std::numbers::pi / 180.0 * i / (kNt - 1);
}

} // namespace wetpack::water::exact_bridge_grid
