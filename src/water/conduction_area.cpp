// Conduction area of a bridge (authors' rule and toroidal neck); see conduction_area.hpp.
#include "wetpack/water/conduction_area.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "wetpack/water/contact_angle.hpp"
#include "wetpack/water/exact_bridge.hpp"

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
  return detail::authors_area<true>(V_br, A_face);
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

namespace {

/// C¹ smoothstep S(t) = 3t² − 2t³ on [0, 1] (0 below, 1 above) and its derivative.
struct Step {
  double w = 0.0, dw = 0.0;
};
Step smoothstep(double t) {
  if (t <= 0.0)
    return {0.0, 0.0};
  if (t >= 1.0)
    return {1.0, 0.0};
  return {t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)};
}

/// Filling angle where the neck closes (ρ2 = 0) on [0, β_max]; requires ρ2(β_max) > 0.
double neck_closing_angle(double R, double D, double theta, double beta_max) {
  double a = 0.0, b = beta_max;
  for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
    const double m = 0.5 * (a + b);
    (toroidal_geometry(R, D, theta, m).rho2 > 0.0 ? b : a) = m;
  }
  return b;
}

} // namespace

ConductionArea toroidal_conduction_area(double R_i, double R_j, double gap, double theta,
                                        double V_br, double A_face) {
  const double R = effective_radius(R_i, R_j);
  const double D = std::max(gap, 0.0);
  if (!(V_br > 0.0))
    return {};
  const ConductionArea authors = authors_conduction_area(V_br, A_face);
  // Ends of the concave branch: V_hi at β + θ = π/2 − margin, V_lo where the neck closes.
  const double beta_max = 0.5 * kPi - kToroidAngleMargin - theta;
  if (beta_max <= 0.0) {
    ConductionArea out = authors;
    out.fallback = true;
    out.authors_weight = 1.0;
    return out;
  }
  const ToroidalGeometry ghi = toroidal_geometry(R, D, theta, beta_max);
  if (ghi.rho2 <= 0.0) {
    ConductionArea out = authors;
    out.fallback = true;
    out.authors_weight = 1.0;
    return out;
  }
  const double V_hi = ghi.V;
  const double dVhi_dtheta = ghi.dV_dtheta - ghi.dV_dbeta; // dβ_max/dθ = −1
  double V_lo = 0.0, dVlo_dtheta = 0.0;
  if (D > 0.0) {
    const double b_lo = neck_closing_angle(R, D, theta, beta_max);
    const ToroidalGeometry glo = toroidal_geometry(R, D, theta, b_lo);
    V_lo = glo.V;
    dVlo_dtheta = glo.dV_dtheta - glo.dV_dbeta * glo.drho2_dtheta / glo.drho2_dbeta;
  }
  // Authors' share w = 1 − (1 − w_hi)(1 − w_lo), each a smoothstep over kToroidBlendBand in
  // ln V inside the concave range: C¹ in V and θ, pure toroid away from both ends.
  const double x_hi = std::log(V_br / V_hi), b = kToroidBlendBand;
  const Step s_hi = smoothstep(1.0 + x_hi / b);
  Step s_lo;
  double x_lo = 0.0;
  if (V_lo > 0.0) {
    x_lo = std::log(V_br / V_lo);
    s_lo = smoothstep(1.0 - x_lo / b);
  }
  const double w = 1.0 - (1.0 - s_hi.w) * (1.0 - s_lo.w);
  if (w >= 1.0) {
    ConductionArea out = authors;
    out.fallback = true;
    out.authors_weight = 1.0;
    return out;
  }
  // ∂w/∂V and ∂w/∂θ (through ln V_hi(θ), ln V_lo(θ)).
  const double dwhi_dV = s_hi.dw / (b * V_br), dwhi_dt = -s_hi.dw / b * dVhi_dtheta / V_hi;
  const double dwlo_dV = V_lo > 0.0 ? -s_lo.dw / (b * V_br) : 0.0;
  const double dwlo_dt = V_lo > 0.0 ? s_lo.dw / b * dVlo_dtheta / V_lo : 0.0;
  const double dw_dV = dwhi_dV * (1.0 - s_lo.w) + dwlo_dV * (1.0 - s_hi.w);
  const double dw_dt = dwhi_dt * (1.0 - s_lo.w) + dwlo_dt * (1.0 - s_hi.w);

  const double beta = toroidal_filling_angle(R, D, theta, V_br);
  if (beta < 0.0) { // cannot happen inside (V_lo, V_hi); keep the authors' rule if it does
    ConductionArea out = authors;
    out.fallback = true;
    out.authors_weight = 1.0;
    return out;
  }
  const ToroidalGeometry g = toroidal_geometry(R, D, theta, beta);
  const double At = kPi * g.rho2 * g.rho2;
  // Implicit function theorem on V(β, θ) = V_br: dβ/dV = 1/V_β, dβ/dθ = −V_θ/V_β.
  const double dA_drho2 = 2.0 * kPi * g.rho2;
  const double dAt_dV = dA_drho2 * g.drho2_dbeta / g.dV_dbeta;
  const double dAt_dt = dA_drho2 * (g.drho2_dtheta - g.drho2_dbeta * g.dV_dtheta / g.dV_dbeta);
  // The authors' rule without its face cap inside the blend; the cap applies to the result.
  const double Aa = std::cbrt(V_br * V_br), dAa_dV = (2.0 / 3.0) * Aa / V_br;
  ConductionArea out;
  out.authors_weight = w;
  out.fallback = w > 0.0;
  out.A = (1.0 - w) * At + w * Aa;
  if (out.A >= A_face) {
    out.A = A_face;
    return out;
  }
  out.dA_dV = (1.0 - w) * dAt_dV + w * dAa_dV + dw_dV * (Aa - At);
  out.dA_dtheta = (1.0 - w) * dAt_dt + dw_dt * (Aa - At);
  return out;
}

ConductionArea conduction_area(AreaRule rule, double R_i, double R_j, double gap, double theta,
                               double V_br, double A_face) {
  if (rule == AreaRule::Toroidal)
    return toroidal_conduction_area(R_i, R_j, gap, theta, V_br, A_face);
  if (rule == AreaRule::ExactNeck) {
    ConductionArea out;
    if (!(V_br > 0.0))
      return out;
    const ExactBridge b = exact_bridge(R_i, R_j, gap, V_br, 1.0, theta);
    out.A = kPi * b.neck * b.neck;
    if (out.A >= A_face) {
      out.A = A_face;
      return out;
    }
    out.dA_dV = 2.0 * kPi * b.neck * b.dneck_dV;
    out.dA_dtheta = 2.0 * kPi * b.neck * b.dneck_dtheta;
    return out;
  }
  return authors_conduction_area(V_br, A_face);
}

ConductionArea detail::other_area_value(AreaRule rule, double R_i, double R_j, double gap,
                                        double theta, double V_br, double A_face) {
  ConductionArea out = conduction_area(rule, R_i, R_j, gap, theta, V_br, A_face);
  out.dA_dV = out.dA_dtheta = out.authors_weight = 0.0;
  return out;
}

} // namespace wetpack::water
