// Parameters of the grain-scale water model (paper Table 1, MODEL.md §2–§3) and their
// validation. Filled by the options reader (PETSc options, outside this module); angles are
// given in degrees on the command line and stored here in radians.
#pragma once

#include <cmath>
#include <limits>
#include <numbers>
#include <string_view>

#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/conduction_area.hpp"
#include "wetpack/water/contact_angle.hpp"

namespace wetpack::water {

/// Degrees to radians.
constexpr double deg_to_rad(double deg) {
  return deg * std::numbers::pi / 180.0;
}
/// Radians to degrees.
constexpr double rad_to_deg(double rad) {
  return rad * 180.0 / std::numbers::pi;
}

/// Default contact-angle range (paper Fig. 3b) in degrees, as the options take it.
inline constexpr double kDefaultThetaMinDeg = 5.0;
inline constexpr double kDefaultThetaMaxDeg = 60.0;

/// Water-model parameters, dimensionless (Table 1 units). Option names in brackets.
struct WaterParams {
  double gamma = 0.01; ///< surface tension γ [-water_gamma]
  double alpha = 10.0; ///< contact-angle coefficient α, θ in rad [-water_alpha]
  double theta_min = deg_to_rad(kDefaultThetaMinDeg); ///< θ_min [rad] [-water_theta_min, deg]
  double theta_max = deg_to_rad(kDefaultThetaMaxDeg); ///< θ_max [rad] [-water_theta_max, deg]
  /// Angle of the bridges present at the start [rad] [-water_theta_initial, deg]; NaN: θ_min.
  /// Bridges formed later start at θ_min (MODEL.md §2).
  double theta_initial = std::numeric_limits<double>::quiet_NaN();
  double initial_angle() const { return std::isnan(theta_initial) ? theta_min : theta_initial; }
  double u_a = 0.01;  ///< atmospheric air pressure u_a [-water_air_pressure]
  double s_rc = 0.98; ///< air-entrapment saturation S_rc [-water_s_rc]
  double formation_gap = kDefaultFormationGap; ///< f in δ ≤ f min(R) [-bridge_formation_gap]
  double formation_water =
      kDefaultFormationWater; ///< V_w,i + V_w,j threshold [-bridge_formation_water]
  FormationRule formation = FormationRule::AuthorsGap; ///< (f = 0 is strict contact)
  RuptureRule rupture = RuptureRule::Paper;            ///< [-bridge_rupture paper|authors]
  AreaRule area = AreaRule::Authors;                   ///< [-water_area authors|toroidal]
  AngleDriver angle_driver = AngleDriver::Bridge;      ///< [-water_angle_driver bridge|pair]
  BridgeLaw law = BridgeLaw::Soulie;                   ///< [-bridge_law soulie|exact]
  /// Soulié's force at D = 0 for every bridge whatever its gap, as the authors' code evaluates
  /// it (its gap variable is zeroed before the force reads it) [-bridge_force_gap contact]
  bool force_at_contact = false;
};

/// Throws wetpack::InputError with a one-line message naming the option when a value is
/// invalid: θ_min > θ_max, an angle outside [0°, 180°), γ ≤ 0, α < 0, S_rc ∉ (0, 1), u_a < 0,
/// a negative formation gap factor or water threshold, or any non-finite value.
void validate(const WaterParams& p);

/// True when the angles reach beyond 90° (θ_max > 90°): the Soulié force stays attractive
/// there although real bridges are repulsive (MODEL.md §2); the caller prints a warning.
bool should_warn_angles(const WaterParams& p);

/// Option-value parsers; throw InputError naming the option on an unknown value.
RuptureRule parse_rupture_rule(std::string_view value); ///< "paper" | "authors" | "exact"
BridgeLaw parse_bridge_law(std::string_view value);     ///< "soulie" | "exact"
AreaRule parse_area_rule(std::string_view value);       ///< "authors" | "toroidal"
AngleDriver parse_angle_driver(std::string_view value); ///< "bridge" | "pair"

/// Option values of the rules (inverse of the parsers), for logs and run metadata.
std::string_view to_string(RuptureRule r);
std::string_view to_string(AreaRule r);
std::string_view to_string(AngleDriver d);
std::string_view to_string(BridgeLaw l);

} // namespace wetpack::water
