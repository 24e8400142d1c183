// Contact sub-model helpers: names, validation, Tsuji restitution, time scales.
#include "wetpack/dem/contact_law.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "wetpack/core/error.hpp"
#include "wetpack/core/sphere.hpp"

namespace wetpack::dem {

NormalModel normal_model_from_name(std::string_view name) {
  if (name == "hertz")
    return NormalModel::hertz;
  throw InputError("unknown normal contact model '" + std::string(name) + "' (valid: hertz)");
}

TangentialModel tangential_model_from_name(std::string_view name) {
  if (name == "none")
    return TangentialModel::none;
  if (name == "spring")
    return TangentialModel::spring;
  throw InputError("unknown tangential contact model '" + std::string(name) +
                   "' (valid: none, spring)");
}

DampingModel damping_model_from_name(std::string_view name) {
  if (name == "none")
    return DampingModel::none;
  if (name == "viscous")
    return DampingModel::viscous;
  if (name == "linear")
    return DampingModel::linear;
  throw InputError("unknown contact damping model '" + std::string(name) +
                   "' (valid: none, viscous, linear)");
}

RollingModel rolling_model_from_name(std::string_view name) {
  if (name == "none")
    return RollingModel::none;
  if (name == "spring")
    return RollingModel::spring;
  if (name == "capdem")
    return RollingModel::capdem;
  throw InputError("unknown rolling resistance model '" + std::string(name) +
                   "' (valid: none, spring, capdem)");
}

TwistingModel twisting_model_from_name(std::string_view name) {
  if (name == "none")
    return TwistingModel::none;
  if (name == "marshall")
    return TwistingModel::marshall;
  if (name == "capdem")
    return TwistingModel::capdem;
  throw InputError("unknown twisting resistance model '" + std::string(name) +
                   "' (valid: none, marshall, capdem)");
}

std::string to_string(NormalModel) {
  return "hertz";
}
std::string to_string(TangentialModel m) {
  return m == TangentialModel::none ? "none" : "spring";
}
std::string to_string(DampingModel m) {
  return m == DampingModel::none ? "none" : m == DampingModel::viscous ? "viscous" : "linear";
}
std::string to_string(RollingModel m) {
  return m == RollingModel::none ? "none" : m == RollingModel::spring ? "spring" : "capdem";
}
std::string to_string(TwistingModel m) {
  return m == TwistingModel::none ? "none" : m == TwistingModel::marshall ? "marshall" : "capdem";
}

ContactModel make_contact_model(const ContactParams& params) {
  if (!(params.grain_modulus > 0.0))
    throw InputError("grain modulus E/(1-nu^2) must be positive, got " +
                     std::to_string(params.grain_modulus));
  if (!(params.poisson >= 0.0 && params.poisson < 0.5))
    throw InputError("Poisson ratio must be in [0, 0.5), got " + std::to_string(params.poisson));
  if (!(params.friction >= 0.0))
    throw InputError("friction coefficient must be >= 0, got " + std::to_string(params.friction));
  if (!(params.kt_over_kn > 0.0))
    throw InputError("kt/kn must be positive, got " + std::to_string(params.kt_over_kn));
  if (params.damping == DampingModel::viscous &&
      !(params.restitution > 0.0 && params.restitution <= 1.0))
    throw InputError("restitution coefficient must be in (0, 1], got " +
                     std::to_string(params.restitution));
  if (params.rolling == RollingModel::spring && !(params.rolling_friction >= 0.0))
    throw InputError("rolling friction coefficient must be >= 0, got " +
                     std::to_string(params.rolling_friction));
  if (params.rolling == RollingModel::spring && !(params.kr_over_kt > 0.0))
    throw InputError("kr/kt must be positive, got " + std::to_string(params.kr_over_kt));
  if (params.damping == DampingModel::linear && !(params.damping_coefficient >= 0.0))
    throw InputError("linear damping coefficient must be >= 0, got " +
                     std::to_string(params.damping_coefficient));
  if ((params.rolling == RollingModel::capdem || params.twisting == TwistingModel::capdem) &&
      !(params.roll_constant >= 0.0))
    throw InputError("rolling constant must be >= 0, got " + std::to_string(params.roll_constant));
  ContactModel m;
  m.params = params;
  m.pair_modulus = pair_modulus(params.grain_modulus, params.grain_modulus);
  m.alpha = params.damping == DampingModel::viscous ? tsuji_alpha(params.restitution) : 0.0;
  return m;
}

namespace {
// Right-hand side of u'' = −u^{3/2} − α u^{1/4} u' (u clamped at 0 inside the powers).
inline double tsuji_rhs(double alpha, double u, double w) {
  const double up = std::max(u, 0.0);
  const double q = std::sqrt(std::sqrt(up)); // u^{1/4}
  return -up * q * q - alpha * q * w;
}
} // namespace

double tsuji_restitution(double alpha) {
  if (alpha <= 0.0)
    return 1.0;
  // The undamped dimensionless collision lasts ≈ 3.2; steps are refined near u = 0 where
  // u^{1/4} is not smooth. The crossing u = 0 is located by linear interpolation.
  double u = 0.0, w = 1.0, t = 0.0;
  const double t_max = 200.0;
  while (t < t_max) {
    const double h = u < 1e-3 ? 2e-6 : 2e-4;
    const double k1u = w, k1w = tsuji_rhs(alpha, u, w);
    const double k2u = w + 0.5 * h * k1w, k2w = tsuji_rhs(alpha, u + 0.5 * h * k1u, k2u);
    const double k3u = w + 0.5 * h * k2w, k3w = tsuji_rhs(alpha, u + 0.5 * h * k2u, k3u);
    const double k4u = w + h * k3w, k4w = tsuji_rhs(alpha, u + h * k3u, k4u);
    const double un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    const double wn = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    if (un <= 0.0 && t > 0.0) {
      const double s = u / (u - un); // fraction of the step to the crossing
      return -(w + s * (wn - w));
    }
    u = un;
    w = wn;
    t += h;
  }
  return std::max(-w, 0.0); // heavily over-damped: the grains barely separate
}

double tsuji_alpha(double restitution) {
  if (!(restitution > 0.0 && restitution <= 1.0))
    throw InputError("restitution coefficient must be in (0, 1], got " +
                     std::to_string(restitution));
  if (restitution == 1.0)
    return 0.0;
  double lo = 0.0, hi = 1.0;
  while (tsuji_restitution(hi) > restitution) {
    hi *= 2.0;
    if (hi > 1e3)
      throw InputError("restitution coefficient too small for Tsuji damping");
  }
  for (int it = 0; it < 40 && hi - lo > 1e-9 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (tsuji_restitution(mid) > restitution ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double tsuji_alpha_fit(double e) {
  // Tsuji's α multiplies √(m k) with m the mass of one of two equal spheres, m = 2 m*.
  return std::numbers::sqrt2 *
         (1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
          18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6));
}

double hertz_collision_time(double e_star, double r_star, double m_star, double v) {
  return 2.868 * std::pow(m_star * m_star / (r_star * e_star * e_star * v), 0.2);
}

double hertz_max_overlap(double e_star, double r_star, double m_star, double v) {
  return std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
}

double rayleigh_time(double radius, double density, double grain_modulus, double poisson) {
  const double shear = 0.5 * grain_modulus * (1.0 - poisson);
  return std::numbers::pi * radius * std::sqrt(density / shear) / (0.1631 * poisson + 0.8766);
}

double critical_time_step(const ContactParams& params, double radius, double mass, double safety) {
  if (!(safety > 0.0))
    throw InputError("DEM time-step safety factor must be positive");
  const double density = mass / sphere_volume(radius);
  return safety * rayleigh_time(radius, density, params.grain_modulus, params.poisson);
}

} // namespace wetpack::dem
