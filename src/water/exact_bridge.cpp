// Exact bridge law by interpolation of the committed Young–Laplace table; see exact_bridge.hpp.
#include "wetpack/water/exact_bridge.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "wetpack/water/exact_bridge_grid.hpp"

namespace wetpack::water {
namespace {
#include "exact_bridge_table.inc"

namespace g = exact_bridge_grid;

/// Catmull–Rom weights of the four nodes i−1..i+2 at fraction t, and their t-derivatives;
/// ghost nodes beyond the ends are linear extrapolations (folded into the weights).
struct Stencil {
  int idx[4];
  double w[4], dw[4];
};

Stencil stencil(double x, int n) {
  x = std::clamp(x, 0.0, static_cast<double>(n - 1));
  int i = std::min(static_cast<int>(std::floor(x)), n - 2);
  const double t = x - i, t2 = t * t, t3 = t2 * t;
  double w[4] = {0.5 * (-t + 2 * t2 - t3), 0.5 * (2 - 5 * t2 + 3 * t3), 0.5 * (t + 4 * t2 - 3 * t3),
                 0.5 * (-t2 + t3)};
  double dw[4] = {0.5 * (-1 + 4 * t - 3 * t2), 0.5 * (-10 * t + 9 * t2), 0.5 * (1 + 8 * t - 9 * t2),
                  0.5 * (-2 * t + 3 * t2)};
  Stencil s{{i - 1, i, i + 1, i + 2}, {}, {}};
  for (int k = 0; k < 4; ++k) {
    s.w[k] = w[k];
    s.dw[k] = dw[k];
  }
  if (i - 1 < 0) { // p_{-1} = 2 p_0 − p_1
    s.w[1] += 2 * s.w[0];
    s.w[2] -= s.w[0];
    s.dw[1] += 2 * s.dw[0];
    s.dw[2] -= s.dw[0];
    s.w[0] = s.dw[0] = 0.0;
    s.idx[0] = 0;
  }
  if (i + 2 > n - 1) { // p_n = 2 p_{n−1} − p_{n−2}
    s.w[2] += 2 * s.w[3];
    s.w[1] -= s.w[3];
    s.dw[2] += 2 * s.dw[3];
    s.dw[1] -= s.dw[3];
    s.w[3] = s.dw[3] = 0.0;
    s.idx[3] = n - 1;
  }
  return s;
}

struct Value3 {
  double f = 0.0, dx = 0.0, dy = 0.0, dz = 0.0; // derivatives in grid units
};

Value3 interp3(const double* table, const Stencil& a, const Stencil& b, const Stencil& c) {
  Value3 out;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        const double p =
            table[(static_cast<std::size_t>(a.idx[i]) * g::kNu + b.idx[j]) * g::kNt + c.idx[k]];
        out.f += a.w[i] * b.w[j] * c.w[k] * p;
        out.dx += a.dw[i] * b.w[j] * c.w[k] * p;
        out.dy += a.w[i] * b.dw[j] * c.w[k] * p;
        out.dz += a.w[i] * b.w[j] * c.dw[k] * p;
      }
  return out;
}

/// ln d_rupt at the nodes.
const std::array<double, g::kNv * g::kNt>& log_rupture() {
  static const std::array<double, g::kNv* g::kNt> table = [] {
    std::array<double, g::kNv * g::kNt> t{};
    for (std::size_t k = 0; k < t.size(); ++k)
      t[k] = std::log(kTableRupture[k]);
    return t;
  }();
  return table;
}

struct Value2 {
  double f = 0.0, dx = 0.0, dz = 0.0;
};

Value2 interp_rupture(const Stencil& a, const Stencil& c) {
  const auto& t = log_rupture();
  Value2 out;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) {
      const double p = t[static_cast<std::size_t>(a.idx[i]) * g::kNt + c.idx[k]];
      out.f += a.w[i] * c.w[k] * p;
      out.dx += a.dw[i] * c.w[k] * p;
      out.dz += a.w[i] * c.dw[k] * p;
    }
  return out;
}

constexpr double kSMax = 1.0 - 1e-6; // gap clamp just below rupture: du/ds stays finite

} // namespace

double exact_bridge_radius(double R_i, double R_j) {
  return 2.0 * R_i * R_j / (R_i + R_j);
}

ExactBridge exact_bridge(double R_i, double R_j, double gap, double V_br, double gamma,
                         double theta) {
  const double Rs = exact_bridge_radius(R_i, R_j);
  const double Rs3 = Rs * Rs * Rs;
  const double v_raw = V_br / Rs3;
  const double lv_raw = v_raw > 0.0 ? std::log(v_raw) : g::kLogVMin;
  const bool v_clamped = !(lv_raw > g::kLogVMin && lv_raw < g::kLogVMax);
  const double lv = std::clamp(lv_raw, g::kLogVMin, g::kLogVMax);
  const double theta_max = g::kThetaMaxDeg * 3.14159265358979323846 / 180.0;
  const bool t_clamped = !(theta > 0.0 && theta < theta_max);
  const double dxv_dlv = (g::kNv - 1) / (g::kLogVMax - g::kLogVMin);
  const double dxt_dt = (g::kNt - 1) / theta_max;
  const Stencil sv = stencil((lv - g::kLogVMin) * dxv_dlv, g::kNv);
  const Stencil st = stencil(std::clamp(theta, 0.0, theta_max) * dxt_dt, g::kNt);

  // Rupture gap (reduced) and the position u of this gap on the stable branch.
  const Value2 lr = interp_rupture(sv, st);
  const double dr = std::exp(lr.f);
  const double dlr_dlv = v_clamped ? 0.0 : lr.dx * dxv_dlv;
  const double dlr_dt = t_clamped ? 0.0 : lr.dz * dxt_dt;
  const double d = std::max(gap, 0.0) / Rs;
  double s = d / dr;
  const bool s_clamped = s >= kSMax;
  s = std::min(s, kSMax);
  const double root = std::sqrt(1.0 - s);
  const double u = 1.0 - root;
  const double du_ds = s_clamped ? 0.0 : 0.5 / root;
  const Stencil su = stencil(g::u_index(u), g::kNu);
  const double dxu_du = 0.5 * (g::kNu - 1) / std::sqrt(std::max(u, 1e-16));

  const Value3 F = interp3(kTableF, sv, su, st);
  const Value3 N = interp3(kTableNeck, sv, su, st);
  const Value3 H = interp3(kTableH, sv, su, st);

  // Chain rule: s = d / d_r(v, θ), so ∂s/∂ln v = −s ∂ln d_r/∂ln v, ∂s/∂θ = −s ∂ln d_r/∂θ.
  const double ds_dlv = -s * dlr_dlv, ds_dt = -s * dlr_dt;
  auto dlv = [&](const Value3& q) {
    return v_clamped ? 0.0 : q.dx * dxv_dlv + q.dy * dxu_du * du_ds * ds_dlv;
  };
  auto dth = [&](const Value3& q) {
    return (t_clamped ? 0.0 : q.dz * dxt_dt) + q.dy * dxu_du * du_ds * ds_dt;
  };
  ExactBridge out;
  const double V_safe = V_br > 0.0 ? V_br : Rs3 * std::exp(g::kLogVMin);
  out.F = gamma * Rs * F.f;
  out.dF_dV = gamma * Rs * dlv(F) / V_safe;
  out.dF_dtheta = gamma * Rs * dth(F);
  out.dF_dgap = gap > 0.0 ? gamma * Rs * F.dy * dxu_du * du_ds / (dr * Rs) : 0.0;
  out.neck = Rs * N.f;
  out.dneck_dV = Rs * dlv(N) / V_safe;
  out.dneck_dtheta = Rs * dth(N);
  out.suction = gamma * H.f / Rs;
  out.rupture_gap = Rs * dr;
  return out;
}

CapillaryForce exact_force(double R_i, double R_j, double gap, double V_br, double gamma,
                           double theta) {
  const ExactBridge b = exact_bridge(R_i, R_j, gap, V_br, gamma, theta);
  return {b.F, b.dF_dV, b.dF_dtheta, b.dF_dgap};
}

CapillaryForce bridge_force(BridgeLaw law, double R_i, double R_j, double gap, double V_br,
                            double gamma, double theta) {
  if (law == BridgeLaw::Exact)
    return exact_force(R_i, R_j, gap, V_br, gamma, theta);
  return soulie_force(R_i, R_j, gap, V_br, gamma, theta);
}

double exact_rupture_gap(double R_i, double R_j, double V_br, double theta) {
  return exact_bridge(R_i, R_j, 0.0, V_br, 1.0, theta).rupture_gap;
}

} // namespace wetpack::water
