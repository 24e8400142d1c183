// Soulié et al. (2006) capillary force, paper eq. (2); see capillary_force.hpp.
#include "wetpack/water/capillary_force.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace wetpack::water {

double reduced_volume(double V_br, double R_i, double R_j) {
  const double R2 = std::max(R_i, R_j);
  return V_br / (R2 * R2 * R2);
}

CapillaryForce soulie_force(double R_i, double R_j, double gap, double V_br, double gamma,
                            double theta) {
  const double R2 = std::max(R_i, R_j);
  const double R2_cubed = R2 * R2 * R2;
  const double D = std::max(gap, 0.0);
  const double v_raw = V_br / R2_cubed;
  const bool floored = !(v_raw > kMinReducedVolume);
  const double v = floored ? kMinReducedVolume : v_raw;
  const double ln_v = std::log(v);

  const double a = -1.1 * std::pow(v, -0.53);
  const double b_theta = -0.148 * ln_v - 0.96; // coefficient of θ²
  const double b = b_theta * theta * theta - 0.0082 * ln_v + 0.48;
  const double c = 0.0018 * ln_v + 0.078;
  const double prefactor = std::numbers::pi * gamma * std::sqrt(R_i * R_j);
  const double e = std::exp(a * D / R2 + b);

  CapillaryForce out;
  out.F = prefactor * (c + e);
  if (!floored) {
    const double da_dv = 1.1 * 0.53 * std::pow(v, -1.53);
    const double db_dv = (-0.148 * theta * theta - 0.0082) / v;
    const double dc_dv = 0.0018 / v;
    const double dF_dv = prefactor * (dc_dv + e * (da_dv * D / R2 + db_dv));
    out.dF_dV = dF_dv / R2_cubed;
  }
  out.dF_dtheta = prefactor * e * 2.0 * b_theta * theta;
  out.dF_dgap = gap >= 0.0 ? prefactor * e * a / R2 : 0.0;
  return out;
}

bool outside_calibration(double v, double theta) {
  return v > kSoulieMaxReducedVolume || theta > kSoulieMaxAngleDeg * std::numbers::pi / 180.0;
}

} // namespace wetpack::water
