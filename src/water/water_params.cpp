// Validation and option-value parsing of the water parameters; see water_params.hpp.
#include "wetpack/water/water_params.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"

namespace wetpack::water {
namespace {

std::string deg(double rad) {
  return format_g(rad_to_deg(rad)) + " deg";
}

void require(bool ok, const std::string& message) {
  if (!ok)
    throw InputError(message);
}

void require_finite(double x, const char* option) {
  require(std::isfinite(x),
          std::string(option) + " must be a finite number (got " + format_g(x) + ")");
}

void check_angle(double rad, const char* option) {
  require_finite(rad, option);
  require(rad >= 0.0 && rad < std::numbers::pi,
          std::string(option) + " (" + deg(rad) + ") must be in [0, 180) deg");
}

} // namespace

void validate(const WaterParams& p) {
  require_finite(p.gamma, "-water_gamma");
  require(p.gamma > 0.0, "-water_gamma (" + format_g(p.gamma) + ") must be > 0");
  require_finite(p.alpha, "-water_alpha");
  require(p.alpha >= 0.0, "-water_alpha (" + format_g(p.alpha) + ") must be >= 0");
  check_angle(p.theta_min, "-water_theta_min");
  check_angle(p.theta_max, "-water_theta_max");
  require(p.theta_min <= p.theta_max, "-water_theta_min (" + deg(p.theta_min) +
                                          ") > -water_theta_max (" + deg(p.theta_max) + ")");
  require(std::isnan(p.theta_initial) ||
              (p.theta_initial >= p.theta_min && p.theta_initial <= p.theta_max),
          "-water_theta_initial (" + deg(p.theta_initial) +
              ") must lie between -water_theta_min (" + deg(p.theta_min) +
              ") and -water_theta_max (" + deg(p.theta_max) + ")");
  require_finite(p.u_a, "-water_air_pressure");
  require(p.u_a >= 0.0, "-water_air_pressure (" + format_g(p.u_a) + ") must be >= 0");
  require_finite(p.s_rc, "-water_s_rc");
  require(p.s_rc > 0.0 && p.s_rc < 1.0, "-water_s_rc (" + format_g(p.s_rc) + ") must be in (0, 1)");
  require_finite(p.formation_gap, "-bridge_formation_gap");
  require(p.formation_gap >= 0.0,
          "-bridge_formation_gap (" + format_g(p.formation_gap) + ") must be >= 0");
  require_finite(p.formation_water, "-bridge_formation_water");
  require(p.formation_water >= 0.0,
          "-bridge_formation_water (" + format_g(p.formation_water) + ") must be >= 0");
  require(!(p.force_at_contact && p.law == BridgeLaw::Exact),
          "-bridge_force_gap contact applies to Soulie's law only (not with -bridge_law exact)");
}

bool should_warn_angles(const WaterParams& p) {
  return p.theta_max > std::numbers::pi / 2.0;
}

RuptureRule parse_rupture_rule(std::string_view value) {
  if (value == "paper")
    return RuptureRule::Paper;
  if (value == "authors")
    return RuptureRule::Authors;
  if (value == "exact")
    return RuptureRule::Exact;
  throw InputError("-bridge_rupture: unknown value '" + std::string(value) +
                   "' (expected paper, authors or exact)");
}

BridgeLaw parse_bridge_law(std::string_view value) {
  if (value == "soulie")
    return BridgeLaw::Soulie;
  if (value == "exact")
    return BridgeLaw::Exact;
  throw InputError("-bridge_law: unknown value '" + std::string(value) +
                   "' (expected soulie or exact)");
}

AreaRule parse_area_rule(std::string_view value) {
  if (value == "authors")
    return AreaRule::Authors;
  if (value == "toroidal")
    return AreaRule::Toroidal;
  throw InputError("-water_area: unknown value '" + std::string(value) +
                   "' (expected authors or toroidal)");
}

AngleDriver parse_angle_driver(std::string_view value) {
  if (value == "bridge")
    return AngleDriver::Bridge;
  if (value == "pair")
    return AngleDriver::Pair;
  throw InputError("-water_angle_driver: unknown value '" + std::string(value) +
                   "' (expected bridge or pair)");
}

std::string_view to_string(RuptureRule r) {
  return r == RuptureRule::Paper ? "paper" : r == RuptureRule::Authors ? "authors" : "exact";
}
std::string_view to_string(AreaRule r) {
  return r == AreaRule::Authors ? "authors" : r == AreaRule::Toroidal ? "toroidal" : "exact_neck";
}
std::string_view to_string(BridgeLaw l) {
  return l == BridgeLaw::Soulie ? "soulie" : "exact";
}
std::string_view to_string(AngleDriver d) {
  return d == AngleDriver::Bridge ? "bridge" : "pair";
}

} // namespace wetpack::water
