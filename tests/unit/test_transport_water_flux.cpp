// Unit tests of the flux laws of the water transport (MODEL.md §4 eq. 10, §5): the sign
// convention (water flows toward higher suction and downward), antisymmetry Q_ij = −Q_ji,
// hydrostatic equilibrium, and the derivatives ∂Q/∂ψ_i, ∂Q/∂ψ_j, ∂Q/∂A against centred
// finite differences.
#include <catch2/catch.hpp>

#include "wetpack/transport/water_flux.hpp"

using namespace wetpack::transport;

TEST_CASE("water_flux: signs, antisymmetry and hydrostatic equilibrium (MODEL.md §4)") {
  const double K0 = 5.0, A = 0.03, ell = 1.02, rho_g = 1e-3, dz = 0.4;
  // Cell i drier (higher suction) than j: water flows into i.
  CHECK(water_flux(K0, A, ell, 0.2, 0.1, 0.0, 0.0).Q > 0.0);
  // Equal suction, i below j (dz < 0): water flows down into i.
  CHECK(water_flux(K0, A, ell, 0.1, 0.1, rho_g, -dz).Q > 0.0);
  const FaceFlux ij = water_flux(K0, A, ell, 0.3, 0.1, rho_g, dz);
  const FaceFlux ji = water_flux(K0, A, ell, 0.1, 0.3, rho_g, -dz);
  CHECK(ij.Q == Approx(-ji.Q).epsilon(1e-14));
  // ψ_i − ψ_j = ρg (z_i − z_j): no flux.
  CHECK(water_flux(K0, A, ell, 0.1 + rho_g * dz, 0.1, rho_g, dz).Q == Approx(0.0).margin(1e-16));
  CHECK(ij.Q == Approx(K0 * A / ell * (0.2 - rho_g * dz)).epsilon(1e-14));
}

TEST_CASE("water_flux and fixed_flux: derivatives match centred finite differences") {
  const double K0 = 5.0, A = 0.03, ell = 1.02, rho_g = 1e-3, dz = -0.7, pi = 0.31, pj = 0.12;
  const FaceFlux q = water_flux(K0, A, ell, pi, pj, rho_g, dz);
  const double h = 1e-6;
  auto Q = [&](double a, double si, double sj) {
    return water_flux(K0, a, ell, si, sj, rho_g, dz).Q;
  };
  CHECK(q.dQ_dpsi_i == Approx((Q(A, pi + h, pj) - Q(A, pi - h, pj)) / (2 * h)).epsilon(1e-8));
  CHECK(q.dQ_dpsi_j == Approx((Q(A, pi, pj + h) - Q(A, pi, pj - h)) / (2 * h)).epsilon(1e-8));
  CHECK(q.dQ_dA ==
        Approx((Q(A + h * A, pi, pj) - Q(A - h * A, pi, pj)) / (2 * h * A)).epsilon(1e-8));
  for (const int s : {+1, -1}) {
    const FaceFlux b = fixed_flux(K0, A, 0.01, s);
    CHECK(b.Q == Approx(s * K0 * A * 0.01).epsilon(1e-15));
    CHECK(b.dQ_dpsi_i == 0.0);
    CHECK(b.dQ_dpsi_j == 0.0);
    CHECK(b.dQ_dA ==
          Approx((fixed_flux(K0, A + h, 0.01, s).Q - fixed_flux(K0, A - h, 0.01, s).Q) / (2 * h))
              .epsilon(1e-8));
  }
}
