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

CapillaryForce soulie_force(double R_i, double R_j, double gap, double V_br, double gamma,
                            double theta) {
  return soulie_force_at<true>(soulie_constants(R_i, R_j, gap, gamma), V_br, theta);
}

bool outside_calibration(double v, double theta) {
  return v > kSoulieMaxReducedVolume || theta > kSoulieMaxAngleDeg * std::numbers::pi / 180.0;
}

} // namespace wetpack::water
