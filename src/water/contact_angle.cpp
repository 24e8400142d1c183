// Contact-angle dynamics, paper eq. (3); see contact_angle.hpp.
#include "wetpack/water/contact_angle.hpp"

#include <algorithm>

namespace wetpack::water {

double effective_radius(double R_i, double R_j) {
  return 2.0 * R_i * R_j / (R_i + R_j);
}

double angle_rate(double R_i, double R_j, double alpha) {
  const double R_eff = effective_radius(R_i, R_j);
  return alpha / (R_eff * R_eff * R_eff);
}

AngleUpdate update_contact_angle(double theta_n, double dX, double R_i, double R_j, double alpha,
                                 double theta_min, double theta_max) {
  return update_contact_angle_at(theta_n, dX, angle_rate(R_i, R_j, alpha), theta_min, theta_max);
}

} // namespace wetpack::water
