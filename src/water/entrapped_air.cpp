// Entrapped-air pressure, paper eq. (4); see entrapped_air.hpp.
#include "wetpack/water/entrapped_air.hpp"

#include <limits>

namespace wetpack::water {

AirPressure entrapped_air_pressure(double S, double S_rc, double u_a) {
  if (!(S > S_rc))
    return {};
  if (S >= 1.0) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return {inf, inf};
  }
  const double one_minus_S = 1.0 - S;
  return {u_a * (S - S_rc) / one_minus_S, u_a * (1.0 - S_rc) / (one_minus_S * one_minus_S)};
}

} // namespace wetpack::water
