// Unit tests of the per-cell and sample suction (paper eq. 7) and the capillary and air stresses
// (paper eq. 6), with the signs of MODEL.md §3: hand-worked two- and three-grain cases, the
// cell/sample identity, the trace identity and the full Jacobian chain
// V_w → V_br → θ → F → ψ against finite differences.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/contact_angle.hpp"
#include "wetpack/water/stress.hpp"
#include "wetpack/water/suction.hpp"

using namespace wetpack::water;
using Tensor3 = wetpack::water::StressTensor;
using wetpack::Vec3;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Tensor3 add(const Tensor3& a, const Tensor3& b) {
  return a + b;
}

/// Bridge term with a given force and no derivatives.
BridgeTerm term(double F, double ell, double share, std::size_t other) {
  BridgeTerm t;
  t.F = F;
  t.ell = ell;
  t.share = share;
  t.other = other;
  return t;
}

} // namespace

TEST_CASE("water: Suction and stress: two grains by hand", "[water][unit]") {
  // R = 0.5 each, ℓ = 1.02 along x, F = 0.02; V_cell = 1.6, V_void = 0.6, V_w = 0.15 (S = 0.25).
  const CellWater cell{1.6, 0.6, 0.15};
  const BridgeTerm b[] = {term(0.02, 1.02, 0.5, 1)};
  double grad[1];
  const CellSuction s = cell_suction(cell, 0.98, 0.01, b, grad);
  // ψ_i = [(1/(3·1.6)) · 0.5 · 0.02 · 1.02] / 0.25 = 0.0085
  CHECK(s.psi == Approx(0.0085).epsilon(1e-13));
  // Sample: V_box = 3.2, S_r = 0.3/1.2 = 0.25; ψ = [0.02·1.02/(3·3.2)]/0.25 = 0.0085.
  const double psi = sample_suction(0.02 * 1.02, 0.0, 3.2, 0.25);
  CHECK(psi == Approx(0.0085).epsilon(1e-13));
  CHECK(normalised_suction(psi, 1.0, 0.01) == Approx(0.85).epsilon(1e-13));
  // σ_cap = −(1/3.2) 0.0204 e_x⊗e_x; σ_air = 0.
  const StressBridge sb[] = {{0.02, 1.02, Vec3{1, 0, 0}, 1.0}};
  const Tensor3 cap = capillary_stress(3.2, sb);
  CHECK(cap.data()[0] == Approx(-0.006375).epsilon(1e-13));
  for (int k = 1; k < 9; ++k)
    CHECK(cap.data()[k] == 0.0);
  CHECK(mean_stress(cap) == Approx(0.002125).epsilon(1e-13));
  CHECK(trace(add(cap, air_stress(0.0, 3.2))) == Approx(-3.0 * 0.25 * psi).epsilon(1e-13));
}

TEST_CASE("water: Suction and stress: three grains with entrapped air, by hand", "[water][unit]") {
  // Radii 0.5, 0.4, 0.6; bridges 0-1 (ℓ 0.92 along x, F 0.03) and 1-2 (ℓ 1.0 along
  // n = (0, 0.6, 0.8), F 0.01). Cell volumes 1.5, 1.0, 2.0; void 0.5, 0.4, 0.8;
  // water 0.2, 0.396, 0.4 → S = 0.4, 0.99, 0.5. S_rc = 0.98, u_a = 0.01 → Δu_1 = 0.01.
  const double S_rc = 0.98, u_a = 0.01;
  const CellWater c0{1.5, 0.5, 0.2}, c1{1.0, 0.4, 0.396}, c2{2.0, 0.8, 0.4};
  const double s0_01 = 0.5 / 0.9, s1_01 = 0.4 / 0.9, s1_12 = 0.4 / 1.0, s2_12 = 0.6 / 1.0;
  CHECK(bridge_share(0.5, 0.4) == Approx(s0_01));
  const BridgeTerm b0[] = {term(0.03, 0.92, s0_01, 1)};
  const BridgeTerm b1[] = {term(0.03, 0.92, s1_01, 0), term(0.01, 1.0, s1_12, 2)};
  const BridgeTerm b2[] = {term(0.01, 1.0, s2_12, 1)};
  double g[2];
  const double psi0 = cell_suction(c0, S_rc, u_a, b0, g).psi;
  const double psi1 = cell_suction(c1, S_rc, u_a, b1, g).psi;
  const double psi2 = cell_suction(c2, S_rc, u_a, b2, g).psi;
  const double du1 = 0.01 * (0.99 - 0.98) / (1.0 - 0.99);
  CHECK(entrapped_air_pressure(0.99, S_rc, u_a).du == Approx(du1).epsilon(1e-12));
  CHECK(psi0 == Approx((1.0 / (3 * 1.5)) * s0_01 * 0.03 * 0.92 / 0.4).epsilon(1e-12));
  CHECK(psi1 == Approx(((1.0 / 3.0) * (s1_01 * 0.03 * 0.92 + s1_12 * 0.01 * 1.0) - du1) / 0.99)
                    .epsilon(1e-10));
  CHECK(psi2 == Approx((1.0 / (3 * 2.0)) * s2_12 * 0.01 * 1.0 / 0.5).epsilon(1e-12));
  CHECK(psi1 < 0.0); // nearly saturated, air pressure wins

  const double V_box = 4.5, S_r = 0.996 / 1.7;
  const double sum_F_ell = 0.03 * 0.92 + 0.01 * 1.0, sum_du_V = du1 * 1.0;
  const double psi = sample_suction(sum_F_ell, sum_du_V, V_box, S_r);
  CHECK(psi == Approx((sum_F_ell / (3 * 4.5) - 0.01 / 4.5) / S_r).epsilon(1e-10));
  // Σ V_cell S_i ψ_i = V_box S_r ψ.
  CHECK(1.5 * 0.4 * psi0 + 1.0 * 0.99 * psi1 + 2.0 * 0.5 * psi2 ==
        Approx(V_box * S_r * psi).epsilon(1e-10));

  // Sample stresses.
  const Vec3 ex{1, 0, 0}, n12{0, 0.6, 0.8};
  const StressBridge sample[] = {{0.03, 0.92, ex, 1.0}, {0.01, 1.0, n12, 1.0}};
  const Tensor3 cap = capillary_stress(V_box, sample);
  const Tensor3 air = air_stress(sum_du_V, V_box);
  CHECK(cap.data()[0] == Approx(-0.0276 / 4.5).epsilon(1e-12));
  CHECK(cap.data()[4] == Approx(-0.01 * 0.36 / 4.5).epsilon(1e-12));
  CHECK(cap.data()[5] == Approx(-0.01 * 0.48 / 4.5).epsilon(1e-12));
  CHECK(cap.data()[7] == cap.data()[5]);
  CHECK(cap.data()[8] == Approx(-0.01 * 0.64 / 4.5).epsilon(1e-12));
  CHECK(air.data()[0] == Approx(0.01 / 4.5).epsilon(1e-10));
  CHECK(air.data()[1] == 0.0);
  CHECK(trace(add(cap, air)) == Approx(-3.0 * S_r * psi).epsilon(1e-10));
  // Per-cell stresses of cell 1: V_cell,1 = 1, shares, σ_air,1 = Δu_1 I.
  const StressBridge cell1[] = {{0.03, 0.92, ex, s1_01}, {0.01, 1.0, n12, s1_12}};
  const Tensor3 cap1 = capillary_stress(1.0, cell1);
  const Tensor3 air1 = air_stress(du1 * 1.0, 1.0);
  CHECK(cap1.data()[0] == Approx(-s1_01 * 0.0276).epsilon(1e-12));
  CHECK(air1.data()[8] == Approx(du1).epsilon(1e-12));
  CHECK(trace(add(cap1, air1)) == Approx(-3.0 * 0.99 * psi1).epsilon(1e-10));
  CHECK(mean_stress(air1) == Approx(-du1).epsilon(1e-12));
}

TEST_CASE("water: Suction sign: positive when dry, negative close to saturation", "[water][unit]") {
  const double theta = 30 * kDeg, gamma = 0.01;
  const double F = soulie_force(0.5, 0.5, 0.01, 0.02, gamma, theta).F;
  std::vector<BridgeTerm> bridges(8, term(F, 1.01, 0.5, 1));
  std::vector<double> grad(bridges.size());
  for (double S : {0.05, 0.3, 0.7, 0.97}) {
    const CellWater c{1.6, 0.6, S * 0.6};
    CHECK(cell_suction(c, 0.98, 0.01, bridges, grad).psi > 0.0);
  }
  const CellWater wet{1.6, 0.6, 0.995 * 0.6};
  CHECK(cell_suction(wet, 0.98, 0.01, bridges, grad).psi < 0.0);
  // ψ_i grows as the cell dries (fixed forces).
  CHECK(cell_suction({1.6, 0.6, 0.06}, 0.98, 0.01, bridges, grad).psi >
        cell_suction({1.6, 0.6, 0.3}, 0.98, 0.01, bridges, grad).psi);
}

TEST_CASE("water: Suction of cells without bridges and of dry cells", "[water][unit]") {
  double none[1];
  const std::span<const BridgeTerm> empty;
  CHECK(cell_suction({1.6, 0.6, 0.3}, 0.98, 0.01, empty, none).psi == 0.0);
  const CellSuction wet = cell_suction({1.6, 0.6, 0.597}, 0.98, 0.01, empty, none);
  const double S = 0.597 / 0.6;
  CHECK(wet.psi == Approx(-0.01 * (S - 0.98) / (1 - S) / S).epsilon(1e-12));
  const double h = 1e-8;
  CHECK(wet.dpsi_dVw_self ==
        Approx((cell_suction({1.6, 0.6, 0.597 + h}, 0.98, 0.01, empty, none).psi -
                cell_suction({1.6, 0.6, 0.597 - h}, 0.98, 0.01, empty, none).psi) /
               (2 * h))
            .epsilon(1e-6));
  CHECK(cell_suction({1.6, 0.6, 0.0}, 0.98, 0.01, empty, none).psi == 0.0);
  const BridgeTerm b[] = {term(0.01, 1.0, 0.5, 1)};
  double g[1];
  CHECK(std::isinf(cell_suction({1.6, 0.6, 0.0}, 0.98, 0.01, b, g).psi));
}

TEST_CASE("water: Cell and sample suction identities on a random network", "[water][unit]") {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t n = 6;
    std::vector<double> R(n), Vcell(n), Vvoid(n), Vw(n);
    for (std::size_t i = 0; i < n; ++i) {
      R[i] = 0.45 + 0.1 * U(rng);
      Vcell[i] = 1.2 + U(rng);
      Vvoid[i] = 0.37 * Vcell[i];
      Vw[i] = Vvoid[i] * (i == 2 ? 0.99 + 0.009 * U(rng) : 0.05 + 0.9 * U(rng));
    }
    struct B {
      std::size_t i, j;
      double F, ell;
      Vec3 nvec;
    };
    std::vector<B> bridges;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        if (U(rng) < 0.6) {
          Vec3 d{U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5};
          d = (1.0 / wetpack::norm(d)) * d;
          bridges.push_back({i, j, 0.02 * U(rng), R[i] + R[j] + 0.05 * U(rng), d});
        }
    double V_box = 0, Vw_tot = 0, Vvoid_tot = 0, sum_du_V = 0, sum_F_ell = 0, lhs = 0;
    std::vector<Tensor3> cell_total(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<BridgeTerm> terms;
      std::vector<StressBridge> stress_terms;
      for (const B& b : bridges) {
        if (b.i != i && b.j != i)
          continue;
        const std::size_t other = b.i == i ? b.j : b.i;
        const double s = bridge_share(R[i], R[other]);
        terms.push_back(term(b.F, b.ell, s, other));
        stress_terms.push_back({b.F, b.ell, b.nvec, s});
      }
      std::vector<double> g(terms.size());
      const double S = Vw[i] / Vvoid[i];
      const AirPressure air = entrapped_air_pressure(S, 0.98, 0.01);
      const double psi_i = cell_suction({Vcell[i], Vvoid[i], Vw[i]}, air, terms, g).psi;
      lhs += Vcell[i] * S * psi_i;
      const Tensor3 ci =
          add(capillary_stress(Vcell[i], stress_terms), air_stress(air.du * Vcell[i], Vcell[i]));
      CHECK(trace(ci) == Approx(-3.0 * S * psi_i).epsilon(1e-10).margin(1e-14));
      V_box += Vcell[i];
      Vw_tot += Vw[i];
      Vvoid_tot += Vvoid[i];
      sum_du_V += air.du * Vcell[i];
    }
    std::vector<StressBridge> all;
    for (const B& b : bridges) {
      sum_F_ell += b.F * b.ell;
      all.push_back({b.F, b.ell, b.nvec, 1.0});
    }
    const double S_r = Vw_tot / Vvoid_tot;
    const double psi = sample_suction(sum_F_ell, sum_du_V, V_box, S_r);
    CHECK(lhs == Approx(V_box * S_r * psi).epsilon(1e-11).margin(1e-15));
    const Tensor3 total = add(capillary_stress(V_box, all), air_stress(sum_du_V, V_box));
    CHECK(trace(total) == Approx(-3.0 * S_r * psi).epsilon(1e-11).margin(1e-15));
  }
}

namespace {

/// A small network evaluated through the whole chain V_w → W, V_br → θ (eq. 3) → F (eq. 2)
/// → ψ_i (eq. 7). Returns ψ and fills the Jacobian J[i][k] = ∂ψ_i/∂V_w,k.
struct Network {
  std::vector<double> R = {0.5, 0.47, 0.53, 0.51};
  std::vector<double> Vcell = {1.6, 1.4, 1.9, 1.7};
  std::vector<double> Vvoid = {0.6, 0.52, 0.7, 0.63};
  std::vector<BridgeEnds> bridges;
  std::vector<double> gap = {0.01, 0.03, 0.0, 0.05};
  std::vector<double> theta_n = {0.4, 0.6, 0.3, 0.8};
  std::vector<double> Vbr_n, pair_n;
  AngleDriver driver = AngleDriver::Bridge;

  explicit Network(const std::vector<double>& Vw_n) {
    const std::size_t pairs[][2] = {{0, 1}, {1, 2}, {0, 2}, {2, 3}};
    for (const auto& p : pairs)
      bridges.push_back({p[0], p[1], bridge_weight(R[p[0]], R[p[1]])});
    std::vector<double> W(R.size());
    sum_bridge_weights(bridges, W);
    for (const BridgeEnds& b : bridges) {
      Vbr_n.push_back(bridge_volume(b.w, Vw_n[b.i], W[b.i], Vw_n[b.j], W[b.j]).V);
      pair_n.push_back(Vw_n[b.i] + Vw_n[b.j]);
    }
  }

  std::vector<double> psi(const std::vector<double>& Vw,
                          std::vector<std::vector<double>>* J = nullptr) const {
    const std::size_t n = R.size();
    std::vector<double> W(n);
    sum_bridge_weights(bridges, W);
    std::vector<std::vector<BridgeTerm>> terms(n);
    for (std::size_t k = 0; k < bridges.size(); ++k) {
      const BridgeEnds& b = bridges[k];
      const BridgeVolume vol = bridge_volume(b.w, Vw[b.i], W[b.i], Vw[b.j], W[b.j]);
      const AngleDriverIncrement inc = angle_driver_increment(
          driver, vol.V, Vbr_n[k], vol.dV_dVw_i, vol.dV_dVw_j, Vw[b.i] + Vw[b.j], pair_n[k]);
      const AngleUpdate ang =
          update_contact_angle(theta_n[k], inc.dX, R[b.i], R[b.j], 10.0, 5 * kDeg, 60 * kDeg);
      const CapillaryForce f = soulie_force(R[b.i], R[b.j], gap[k], vol.V, 0.01, ang.theta);
      const ForceWaterGradient g = bridge_force_water_gradient(f, vol, ang, driver);
      const double ell = R[b.i] + R[b.j] + gap[k];
      terms[b.i].push_back({f.F, ell, bridge_share(R[b.i], R[b.j]), g.dF_dVw_i, g.dF_dVw_j, b.j});
      terms[b.j].push_back({f.F, ell, bridge_share(R[b.j], R[b.i]), g.dF_dVw_j, g.dF_dVw_i, b.i});
    }
    std::vector<double> out(n);
    if (J)
      J->assign(n, std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<double> g(terms[i].size());
      const CellSuction s = cell_suction({Vcell[i], Vvoid[i], Vw[i]}, 0.95, 0.01, terms[i], g);
      out[i] = s.psi;
      if (J) {
        (*J)[i][i] += s.dpsi_dVw_self;
        for (std::size_t b = 0; b < terms[i].size(); ++b)
          (*J)[i][terms[i][b].other] += g[b];
      }
    }
    return out;
  }
};

} // namespace

TEST_CASE("water: Suction Jacobian through bridge volume, contact angle and force matches finite "
          "differences",
          "[water][unit]") {
  const std::vector<double> Vw_n = {0.2, 0.3, 0.5, 0.61}; // cell 3 above S_rc = 0.95
  const std::vector<double> Vw = {0.201, 0.2995, 0.5008, 0.6102};
  for (AngleDriver driver : {AngleDriver::Bridge, AngleDriver::Pair}) {
    Network net(Vw_n);
    net.driver = driver;
    std::vector<std::vector<double>> J;
    const std::vector<double> psi = net.psi(Vw, &J);
    for (std::size_t k = 0; k < Vw.size(); ++k) {
      const double h = 1e-7;
      std::vector<double> plus = Vw, minus = Vw;
      plus[k] += h;
      minus[k] -= h;
      const std::vector<double> pp = net.psi(plus), pm = net.psi(minus);
      for (std::size_t i = 0; i < Vw.size(); ++i) {
        INFO("driver=" << (driver == AngleDriver::Bridge ? "bridge" : "pair") << " i=" << i
                       << " k=" << k);
        CHECK(J[i][k] == Approx((pp[i] - pm[i]) / (2 * h)).epsilon(1e-6).margin(1e-9));
      }
    }
    CHECK(J[0][3] == 0.0); // cells 0 and 3 share no bridge
    CHECK(psi[3] < psi[2]);
  }
}
