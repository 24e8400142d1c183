// Contact-angle dynamics, paper eq. (3); see contact_angle.hpp.
#include "wetpack/water/contact_angle.hpp"

#include <algorithm>

namespace wetpack::water {

double effective_radius(double R_i, double R_j) {
  return 2.0 * R_i * R_j / (R_i + R_j);
}

AngleUpdate update_contact_angle(double theta_n, double dX, double R_i, double R_j, double alpha,
                                 double theta_min, double theta_max) {
  const double R_eff = effective_radius(R_i, R_j);
  const double rate = alpha / (R_eff * R_eff * R_eff);
  const double start = std::clamp(theta_n, theta_min, theta_max);
  const double trial = start + rate * dX;
  AngleUpdate out;
  // At exactly θ_min (e.g. dX = 0 from a bridge resting at θ_min) the right derivative is
  // returned: every driver increases with the water (∂ΔX/∂V_w > 0), so this is the derivative
  // a forward difference sees, and the one a wetting Newton step needs. A fixed angle
  // (θ_min = θ_max) never moves.
  if (theta_min == theta_max) {
    out.theta = theta_min;
  } else if (trial < theta_min) {
    out.theta = theta_min;
  } else if (trial >= theta_max) {
    out.theta = theta_max;
  } else {
    out.theta = trial;
    out.dtheta_dX = rate;
  }
  return out;
}

AngleDriverIncrement angle_driver_increment(AngleDriver driver, double V_br_new, double V_br_old,
                                            double dVbr_dVw_i, double dVbr_dVw_j,
                                            double pair_water_new, double pair_water_old) {
  if (driver == AngleDriver::Pair)
    return {pair_water_new - pair_water_old, 1.0, 1.0};
  return {V_br_new - V_br_old, dVbr_dVw_i, dVbr_dVw_j};
}

} // namespace wetpack::water
