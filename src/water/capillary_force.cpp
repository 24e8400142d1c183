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

SoulieConstants soulie_constants(double R_i, double R_j, double gap, double gamma) {
  SoulieConstants k;
  k.R2 = std::max(R_i, R_j);
  k.R2_cubed = k.R2 * k.R2 * k.R2;
  k.D = std::max(gap, 0.0);
  k.gap = gap;
  k.prefactor = std::numbers::pi * gamma * std::sqrt(R_i * R_j);
  return k;
}

template <bool Derivatives>
CapillaryForce soulie_force_at(const SoulieConstants& k, double V_br, double theta) {
  const double R2 = k.R2, R2_cubed = k.R2_cubed, D = k.D, prefactor = k.prefactor;
  const double v_raw = V_br / R2_cubed;
  const bool floored = !(v_raw > kMinReducedVolume);
  const double v = floored ? kMinReducedVolume : v_raw;
  const double ln_v = std::log(v);

  const double a = -1.1 * std::pow(v, -0.53);
  const double b_theta = -0.148 * ln_v - 0.96; // coefficient of θ²
  const double b = b_theta * theta * theta - 0.0082 * ln_v + 0.48;
  const double c = 0.0018 * ln_v + 0.078;
  const double e = std::exp(a * D / R2 + b);

  CapillaryForce out;
  out.F = prefactor * (c + e);
  if constexpr (Derivatives) {
    if (!floored) {
      const double da_dv = 1.1 * 0.53 * std::pow(v, -1.53);
      const double db_dv = (-0.148 * theta * theta - 0.0082) / v;
      const double dc_dv = 0.0018 / v;
      const double dF_dv = prefactor * (dc_dv + e * (da_dv * D / R2 + db_dv));
      out.dF_dV = dF_dv / R2_cubed;
    }
    out.dF_dtheta = prefactor * e * 2.0 * b_theta * theta;
    out.dF_dgap = k.gap >= 0.0 ? prefactor * e * a / R2 : 0.0;
  }
  return out;
}

template CapillaryForce soulie_force_at<true>(const SoulieConstants&, double, double);
template CapillaryForce soulie_force_at<false>(const SoulieConstants&, double, double);

CapillaryForce soulie_force(double R_i, double R_j, double gap, double V_br, double gamma,
                            double theta) {
  return soulie_force_at<true>(soulie_constants(R_i, R_j, gap, gamma), V_br, theta);
}

bool outside_calibration(double v, double theta) {
  return v > kSoulieMaxReducedVolume || theta > kSoulieMaxAngleDeg * std::numbers::pi / 180.0;
}

} // namespace wetpack::water
