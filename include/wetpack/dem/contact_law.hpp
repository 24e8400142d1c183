// Dry contact law between two spheres, composed of sub-models chosen at run time by name
// (MODEL.md §6; LAMMPS `pair granular` style: one small pure function per sub-model).
//
//   normal      hertz:   F_n = (4/3) E* √R* δ^{3/2},  dF_n/dδ = 2 E* √(R* δ)
//                        elastic energy U = (8/15) E* √R* δ^{5/2}
//   damping     none | viscous (Tsuji, Tanaka & Ishida 1992, Powder Technol. 71:239, eq. 14):
//                        F_d = −α √(m* k_n) δ^{1/4} dδ/dt,  k_n = (4/3) E* √R*
//               i.e. −α √(m* F_n/δ) v_n. By scaling, the coefficient of restitution depends on
//               α only (not on the impact velocity); e(α) is the solution of the dimensionless
//               ODE u'' = −u^{3/2} − α u^{1/4} u', u(0) = 0, u'(0) = 1, e = −u'(t_end)
//               (tsuji_restitution), inverted by bisection (tsuji_alpha). Tsuji's polynomial
//               fit α(e) is kept for reference (tsuji_alpha_fit).
//               | linear: F_d = −c v_n with a constant c (damping_coefficient), the normal
//               dashpot of the authors' code (CapDEM, c = 0.1), on every touching pair and on
//               every bond that pulls at a gap (DemSolver).
//   tangential  none | spring: incremental spring ξ (history, rotated into the current tangent
//               plane with its length kept), F_t = −k_t ξ, k_t = κ dF_n/dδ (κ = kt_over_kn,
//               default 2/3, Mindlin's 2(1−ν)/(2−ν) for ν = 0.5); Coulomb cone |F_t| ≤ μ F_n
//               with F_n the elastic Hertz force; on sliding ξ is truncated to the cone.
//   rolling     none | spring: elastic-plastic rolling spring (Iwashita & Oda 1998, J. Eng.
//               Mech. 124:285; YADE's rolling moment, LAMMPS `rolling sds` without its
//               damping): θ_r (history) accumulates the relative rolling rotation
//               (ω_i − ω_j)_t dt, the part of ω_i − ω_j normal to n (the twist along n is
//               left free), rotated into the current tangent plane with its length kept;
//               M_r = −k_r θ_r on grain i (+M_r on j), k_r = β_r k_t R*² (β_r = kr_over_kt);
//               limit |M_r| ≤ μ_r R* F_n (μ_r = rolling_friction, F_n the elastic Hertz force);
//               beyond it M_r is scaled back to the limit and θ_r truncated (plastic rolling).
//   twisting    none | marshall (Marshall 2009, J. Comput. Phys. 228:1541, eq. 37–39; LAMMPS
//               `twisting marshall`): ψ (history) accumulates the relative twist
//               (ω_i − ω_j)·n dt; M_tw = −k_tw ψ n on grain i, k_tw = ½ k_t a², limit
//               |M_tw| ≤ ⅔ μ a F_n, a = √(R* δ) the Hertz contact radius (no parameters of its
//               own: the tangential stiffness and friction on the contact disc); beyond the
//               limit ψ is truncated.
//   rolling and twisting capdem: the authors' code's moment springs (CapDEM `contact.cpp`):
//               k_r = k_tw = (4/3) (dF_n/dδ) a² = (8/3) E* a³ (for their normal law
//               F_n = E a_c δ, a_c = √(2R*δ) = √2 a, this is their E a_c³); limits
//               c_r μ a_c F_n (rolling) and c_r a_c F_n (twist, without μ), c_r = roll_constant
//               (their ROLL_CONSTANT, 1), F_n the elastic Hertz force. The torque is k θ on the
//               accumulated rotation (theirs adds k dθ each step: the same at a steady overlap).
//
// Pair moduli: E* = 1/(1/E1' + 1/E2') with E' = E/(1−ν²) per grain (1000 in the paper's
// units, so E* = 500 for equal grains), R* = RiRj/(Ri+Rj), m* = mimj/(mi+mj).
#pragma once
#include <cmath>
#include <string>
#include <string_view>

#include "wetpack/core/vec3.hpp"

namespace wetpack::dem {

enum class NormalModel { hertz };
enum class TangentialModel { none, spring };
enum class DampingModel { none, viscous, linear };
enum class RollingModel { none, spring, capdem };
enum class TwistingModel { none, marshall, capdem };

/// Parses "hertz"; throws InputError naming the valid choices otherwise.
NormalModel normal_model_from_name(std::string_view name);
/// Parses "none" | "spring"; throws InputError otherwise.
TangentialModel tangential_model_from_name(std::string_view name);
/// Parses "none" | "viscous" | "linear"; throws InputError otherwise.
DampingModel damping_model_from_name(std::string_view name);
/// Parses "none" | "spring" | "capdem"; throws InputError otherwise.
RollingModel rolling_model_from_name(std::string_view name);
/// Parses "none" | "marshall" | "capdem"; throws InputError otherwise.
TwistingModel twisting_model_from_name(std::string_view name);
std::string to_string(NormalModel m);
std::string to_string(TangentialModel m);
std::string to_string(DampingModel m);
std::string to_string(RollingModel m);
std::string to_string(TwistingModel m);

/// User-facing contact parameters (dimensionless paper units unless a scene sets SI data).
struct ContactParams {
  NormalModel normal = NormalModel::hertz;
  TangentialModel tangential = TangentialModel::spring;
  DampingModel damping = DampingModel::viscous;
  double grain_modulus = 1000.0;    ///< E/(1−ν²) of one grain [stress]
  double poisson = 0.3;             ///< ν, used only for the shear modulus in the Rayleigh time
  double friction = 0.5;            ///< Coulomb coefficient μ [-]
  double kt_over_kn = 2.0 / 3.0;    ///< κ = k_t / (dF_n/dδ) [-]
  double restitution = 0.5;         ///< normal coefficient of restitution e ∈ (0, 1] (viscous)
  double damping_coefficient = 0.1; ///< c of the linear dashpot F_d = −c v_n [force·time/length]
  RollingModel rolling = RollingModel::none;
  double rolling_friction = 0.1; ///< μ_r: |M_r| ≤ μ_r R* F_n (rolling spring) [-]
  double kr_over_kt = 1.0;       ///< β_r = k_r / (k_t R*²) (rolling spring) [-]
  TwistingModel twisting = TwistingModel::none;
  double roll_constant = 1.0; ///< c_r of the capdem rolling and twisting limits [-]
};

/// Contact model ready to evaluate: parameters plus derived constants. Build with
/// make_contact_model.
struct ContactModel {
  ContactParams params;
  double pair_modulus = 500.0; ///< E* of two grains of modulus grain_modulus [stress]
  double alpha = 0.0;          ///< Tsuji damping coefficient α for params.restitution [-]
};

/// Validates the parameters (throws InputError) and derives E* and α.
ContactModel make_contact_model(const ContactParams& params);

/// E* = 1/(1/E1' + 1/E2') [stress].
inline double pair_modulus(double e1, double e2) {
  return 1.0 / (1.0 / e1 + 1.0 / e2);
}
/// R* = R1 R2 / (R1 + R2) [length].
inline double reduced_radius(double r1, double r2) {
  return r1 * r2 / (r1 + r2);
}
/// m* = m1 m2 / (m1 + m2) [mass].
inline double reduced_mass(double m1, double m2) {
  return m1 * m2 / (m1 + m2);
}

/// Hertz normal force and its tangent stiffness at overlap δ ≥ 0.
struct HertzForce {
  double force = 0.0;     ///< F_n = (4/3) E* √R* δ^{3/2} [force], repulsive
  double stiffness = 0.0; ///< dF_n/dδ = 2 E* √(R* δ) [force/length]
};
inline HertzForce hertz_normal(double e_star, double r_star, double delta) {
  const double a = std::sqrt(r_star * delta); // contact radius [length]
  return {(4.0 / 3.0) * e_star * a * delta, 2.0 * e_star * a};
}
/// Elastic energy stored in a Hertz contact, (8/15) E* √R* δ^{5/2} [energy].
inline double hertz_energy(double e_star, double r_star, double delta) {
  return (8.0 / 15.0) * e_star * std::sqrt(r_star * delta) * delta * delta;
}

/// Tsuji viscous normal force α √(m* F_n/δ) v_n [force], counted repulsive like F_n: the
/// total repulsion is F_n + this. v_n = dδ/dt [length/time] (> 0 while approaching).
inline double tsuji_damping(double alpha, double m_star, double f_n, double delta, double v_n) {
  return delta > 0.0 ? alpha * std::sqrt(m_star * f_n / delta) * v_n : 0.0;
}

/// e(α) for Tsuji damping: RK4 integration of the dimensionless ODE above (relative error
/// < 1e-7). α ≥ 0 [-]; returns e ∈ (0, 1].
double tsuji_restitution(double alpha);
/// Inverse of tsuji_restitution by bisection: α such that e(α) = e, e ∈ (0, 1] [-].
double tsuji_alpha(double restitution);
/// Tsuji et al. (1992) polynomial fit α(e) = 1.2728 − 4.2783 e + 11.087 e² − 22.348 e³
/// + 27.467 e⁴ − 18.022 e⁵ + 4.8218 e⁶, times √2 because Tsuji's α multiplies √(m k) with m
/// the mass of one of two equal spheres (m = 2 m*). Reference only; tsuji_alpha is exact.
double tsuji_alpha_fit(double restitution);

/// Rotates a spring ξ into the tangent plane of unit normal n, keeping its length.
inline Vec3 rotate_spring(const Vec3& xi, const Vec3& n) {
  const double len2 = dot(xi, xi);
  if (len2 == 0.0)
    return xi;
  Vec3 p = xi - dot(xi, n) * n;
  const double p2 = dot(p, p);
  return p2 > 0.0 ? p * std::sqrt(len2 / p2) : Vec3{};
}

/// Tangential spring with Coulomb limit. `xi` [length] is the history, already rotated and
/// advanced by v_t dt; on sliding it is truncated to the cone. Returns F_t on grain i [force].
inline Vec3 tangential_spring(double k_t, double mu, double f_n, Vec3& xi) {
  Vec3 f = -k_t * xi;
  const double f2 = dot(f, f);
  const double limit = mu * f_n;
  if (f2 > limit * limit) {
    f *= limit / std::sqrt(f2);
    xi = (-1.0 / k_t) * f;
  }
  return f;
}

/// Rolling part of the relative spin w_rel = ω_i − ω_j at unit normal n: w_rel minus its
/// twist (component along n) [1/time].
inline Vec3 rolling_spin(const Vec3& w_rel, const Vec3& n) {
  return w_rel - dot(w_rel, n) * n;
}

/// Rolling spring with its plastic limit. `theta` [rad] is the history, already rotated into
/// the tangent plane and advanced by the rolling spin times dt; k_r [torque/rad] ≥ 0, limit
/// = μ_r R* F_n [torque] ≥ 0. When |k_r θ| exceeds the limit the torque is scaled back to it
/// and θ truncated to match (the excess rotation is plastic). Returns M_r on grain i; grain j
/// receives −M_r from its own side of the pair [torque].
inline Vec3 rolling_spring(double k_r, double limit, Vec3& theta) {
  Vec3 m = -k_r * theta;
  const double m2 = dot(m, m);
  if (m2 > limit * limit) {
    m *= limit / std::sqrt(m2);
    theta = (-1.0 / k_r) * m;
  }
  return m;
}

/// Twisting spring with its plastic limit (Marshall). `psi` [rad] is the history, already
/// advanced by (ω_i − ω_j)·n dt; k_tw = ½ k_t a² [torque/rad], limit = ⅔ μ a F_n [torque].
/// Returns the twisting torque on grain i about n (M_tw = returned value × n) [torque].
inline double twisting_spring(double k_tw, double limit, double& psi) {
  double m = -k_tw * psi;
  if (std::abs(m) > limit) {
    m = std::copysign(limit, m);
    psi = -m / k_tw;
  }
  return m;
}

/// Stiffness of the capdem rolling and twisting springs, (4/3) (dF_n/dδ) a² with a² = R* δ
/// [torque/rad]: the authors' E a_c³ (a_c = √(2 R* δ)) for their normal law.
inline double capdem_moment_stiffness(double hertz_stiffness, double a2) {
  return (4.0 / 3.0) * hertz_stiffness * a2;
}
/// The authors' contact radius a_c = √(2 R* δ) from a² = R* δ [length].
inline double capdem_contact_radius(double a2) {
  return std::sqrt(2.0 * a2);
}

/// Elastic energy ½ k_r |θ|² held by a rolling spring [energy].
inline double rolling_energy(double k_r, const Vec3& theta) {
  return 0.5 * k_r * dot(theta, theta);
}

/// Hertz collision duration t_c = 2.868 (m*² / (R* E*² v))^{1/5} at impact speed v [time].
double hertz_collision_time(double e_star, double r_star, double m_star, double v);
/// Peak overlap of an undamped head-on Hertz collision from ½ m* v² = (8/15) E* √R* δ^{5/2}.
double hertz_max_overlap(double e_star, double r_star, double m_star, double v);
/// Rayleigh time π R √(ρ/G) / (0.1631 ν + 0.8766), G = E'(1−ν)/2 (E' = E/(1−ν²)) [time].
double rayleigh_time(double radius, double density, double grain_modulus, double poisson);
/// Critical DEM step safety × t_Rayleigh for a grain of radius r [length], mass m [mass].
/// Callers take the minimum over all grains (the smallest, lightest grain limits).
double critical_time_step(const ContactParams& params, double radius, double mass,
                          double safety = 0.2);

} // namespace wetpack::dem
