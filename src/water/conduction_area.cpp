// Conduction area of a bridge (authors' rule and toroidal neck); see conduction_area.hpp.
#include "wetpack/water/conduction_area.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "wetpack/water/contact_angle.hpp"

namespace wetpack::water {
namespace {

constexpr double kPi = std::numbers::pi;

/// Forward-mode dual number carrying derivatives with respect to β and θ.
struct Dual {
  double v = 0.0, db = 0.0, dt = 0.0;
};
Dual operator+(Dual a, Dual b) {
  return {a.v + b.v, a.db + b.db, a.dt + b.dt};
}
Dual operator-(Dual a, Dual b) {
  return {a.v - b.v, a.db - b.db, a.dt - b.dt};
}
Dual operator*(Dual a, Dual b) {
  return {a.v * b.v, a.db * b.v + a.v * b.db, a.dt * b.v + a.v * b.dt};
}
Dual operator/(Dual a, Dual b) {
  const double inv = 1.0 / b.v;
  return {a.v * inv, (a.db - a.v * inv * b.db) * inv, (a.dt - a.v * inv * b.dt) * inv};
}
Dual operator*(double s, Dual a) {
  return {s * a.v, s * a.db, s * a.dt};
}
Dual operator-(double s, Dual a) {
  return {s - a.v, -a.db, -a.dt};
}
Dual sin(Dual a) {
  return {std::sin(a.v), std::cos(a.v) * a.db, std::cos(a.v) * a.dt};
}
Dual cos(Dual a) {
  return {std::cos(a.v), -std::sin(a.v) * a.db, -std::sin(a.v) * a.dt};
}

} // namespace

ConductionArea authors_conduction_area(double V_br, double A_face) {
  ConductionArea out;
  if (!(V_br > 0.0))
    return out;
  const double a = std::cbrt(V_br * V_br);
  if (a < A_face) {
    out.A = a;
    out.dA_dV = (2.0 / 3.0) * a / V_br;
  } else {
    out.A = A_face;
  }
  return out;
}

ToroidalGeometry toroidal_geometry(double R, double D, double theta, double beta) {
  const Dual b{beta, 1.0, 0.0};
  const Dual t{theta, 0.0, 1.0};
  const Dual phi = b + t;
  const Dual sin_phi = sin(phi);
  const Dual h = R * (1.0 - cos(b));
  const Dual x_c = h + Dual{0.5 * D, 0.0, 0.0};
  const Dual r1 = x_c / cos(phi);
  const Dual rho2 = R * sin(b) - r1 * (1.0 - sin_phi);
  const Dual a = rho2 + r1;
  const Dual revolution = (a * a + r1 * r1) * x_c - (1.0 / 3.0) * (x_c * x_c * x_c) -
                          a * (x_c * r1 * sin_phi + r1 * r1 * (0.5 * kPi - phi));
  const Dual caps = (2.0 * kPi / 3.0) * (h * h * (3.0 * R - h));
  const Dual V = 2.0 * kPi * revolution - caps;
  return {V.v, V.db, V.dt, rho2.v, rho2.db, rho2.dt, r1.v};
}

double toroidal_filling_angle(double R, double D, double theta, double V_br) {
  const double beta_max = 0.5 * kPi - kToroidAngleMargin - theta;
  if (!(V_br > 0.0) || beta_max <= 0.0)
    return -1.0;
  // Lower end of the concave branch: β = 0 for touching spheres, else the β where ρ2 = 0.
  double lo = 0.0;
  if (D > 0.0) {
    if (toroidal_geometry(R, D, theta, beta_max).rho2 <= 0.0)
      return -1.0;
    double a = 0.0, b = beta_max;
    for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
      const double m = 0.5 * (a + b);
      (toroidal_geometry(R, D, theta, m).rho2 > 0.0 ? b : a) = m;
    }
    lo = b;
  }
  double hi = beta_max;
  const double V_lo = D > 0.0 ? toroidal_geometry(R, D, theta, lo).V : 0.0;
  const double V_hi = toroidal_geometry(R, D, theta, hi).V;
  if (V_br < V_lo || V_br > V_hi)
    return -1.0;
  // Safeguarded Newton on f(β) = V(β) − V_br with the bracket [lo, hi], f(lo) ≤ 0 ≤ f(hi).
  double beta = lo + (hi - lo) * (V_br - V_lo) / (V_hi - V_lo);
  for (int it = 0; it < 200; ++it) {
    const ToroidalGeometry g = toroidal_geometry(R, D, theta, beta);
    const double f = g.V - V_br;
    if (f == 0.0)
      return beta;
    (f < 0.0 ? lo : hi) = beta;
    double next = beta - f / g.dV_dbeta;
    if (!(next > lo && next < hi) || !std::isfinite(next))
      next = 0.5 * (lo + hi);
    const double step = std::abs(next - beta);
    beta = next;
    if (step <= 1e-15 * std::max(beta, 1e-3) || hi - lo <= 1e-16)
      break;
  }
  return beta;
}

ConductionArea toroidal_conduction_area(double R_i, double R_j, double gap, double theta,
                                        double V_br, double A_face) {
  const double R = effective_radius(R_i, R_j);
  const double D = std::max(gap, 0.0);
  if (!(V_br > 0.0))
    return {};
  const double beta = toroidal_filling_angle(R, D, theta, V_br);
  if (beta < 0.0) {
    ConductionArea out = authors_conduction_area(V_br, A_face);
    out.fallback = true;
    return out;
  }
  const ToroidalGeometry g = toroidal_geometry(R, D, theta, beta);
  ConductionArea out;
  out.A = kPi * g.rho2 * g.rho2;
  if (out.A >= A_face) {
    out.A = A_face;
    return out;
  }
  // Implicit function theorem on V(β, θ) = V_br: dβ/dV = 1/V_β, dβ/dθ = −V_θ/V_β.
  const double dA_drho2 = 2.0 * kPi * g.rho2;
  out.dA_dV = dA_drho2 * g.drho2_dbeta / g.dV_dbeta;
  out.dA_dtheta = dA_drho2 * (g.drho2_dtheta - g.drho2_dbeta * g.dV_dtheta / g.dV_dbeta);
  return out;
}

ConductionArea conduction_area(AreaRule rule, double R_i, double R_j, double gap, double theta,
                               double V_br, double A_face) {
  if (rule == AreaRule::Toroidal)
    return toroidal_conduction_area(R_i, R_j, gap, theta, V_br, A_face);
  return authors_conduction_area(V_br, A_face);
}

} // namespace wetpack::water
