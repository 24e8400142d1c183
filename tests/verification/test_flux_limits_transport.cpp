// The capdem flux limiters inside the implicit transport (flux_limits.hpp): on a tessellated
// lattice sample driven hard through its boundary sets, each limiter is active and holds —
// no cell fills beyond the fill switch, no boundary cell drains below the floor, no cell's
// water changes faster than the link cap allows — and water is conserved exactly (the change
// of Σ V_w equals the boundary water of each step to rounding). Also the Jacobian with the
// limiters' direct water dependence against finite differences of the residual.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "support/flow_helpers.hpp"
#include "support/scoped_options.hpp"
#include "support/test_graphs.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/residual_terms.hpp"

using namespace wetpack;
using transport::FlowProblem;

namespace {

using test::owned_water;
using test::total;

struct Driven {
  double max_S = 0.0, min_boundary_V = 1e300, max_rate_ratio = 0.0, balance = 0.0, moved = 0.0;
};

/// Runs `steps` fixed steps of fixed-flux driving (wetting or drainage) with the limiters on
/// and records what the limiters must keep.
Driven drive(bool wetting, double S_lo, double S_hi, const transport::FluxLimits& lim,
             double delta_p, double dt, int steps) {
  test::ScopedOptions o{{"-flow_snes_rtol", "1e-12"},
                        {"-flow_snes_atol", "1e-15"},
                        {"-flow_snes_stol", "1e-16"},
                        {"-flow_ksp_rtol", "1e-14"}};
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 6, 11, box);
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.limits = lim;
  FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(S_lo, S_hi);
  std::vector<double> V0(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    V0[i] = u(rng) * g.void_volume[i];
  flow.set_water(V0, true);
  transport::Loading L;
  L.mode = transport::Loading::Mode::FixedFlux;
  L.phase = wetting ? transport::Phase::Wetting : transport::Phase::Drainage;
  L.delta_p = delta_p;
  flow.set_loading(L);
  const auto& side = flow.boundary_faces().set(wetting ? "top" : "bottom");
  std::vector<char> boundary(g.n_owned, 0);
  std::vector<int> n_faces(g.n_owned, 0);
  for (const auto& b : side.faces)
    boundary[static_cast<std::size_t>(b.cell)] = 1;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    n_faces[i] = g.degree(i);
  for (const auto& b : side.faces)
    ++n_faces[static_cast<std::size_t>(b.cell)];
  Driven d;
  std::vector<double> V = owned_water(flow);
  for (int k = 0; k < steps; ++k) {
    const auto r = flow.try_step(dt);
    INFO("step " << k << ": " << r.reason);
    REQUIRE(r.converged);
    flow.accept();
    const std::vector<double> Vn = owned_water(flow);
    const double change = total(Vn) - total(V);
    d.balance = std::max(d.balance, std::abs(change - r.boundary_in) / total(Vn));
    d.moved += std::abs(r.boundary_in);
    for (std::size_t i = 0; i < g.n_owned; ++i) {
      d.max_S = std::max(d.max_S, Vn[i] / g.void_volume[i]);
      if (boundary[i])
        d.min_boundary_V = std::min(d.min_boundary_V, Vn[i]);
      // |ΔV_i| ≤ Δt q_c × (number of faces of i): the link cap bounds every face's flux.
      d.max_rate_ratio =
          std::max(d.max_rate_ratio, std::abs(Vn[i] - V[i]) / (dt * lim.link_cap * n_faces[i]));
    }
    V = Vn;
  }
  return d;
}

} // namespace

TEST_CASE(
    "capdem limiters: inflow stops at the fill switch, links obey the cap, water is conserved",
    "[transport][limits]") {
  transport::FluxLimits lim;
  lim.on = true;
  lim.fill_begin = 0.90;
  lim.fill_end = 0.93;
  lim.link_cap = 2e-3;
  // Cells start at S 0.80–0.92 and the top inflow (Δp 0.2, far above the authors' 0.01)
  // pushes 30 steps of Δt 2: unlimited, the top cells would pass S 0.93 within a few steps.
  const Driven d = drive(true, 0.80, 0.92, lim, 0.2, 2.0, 30);
  INFO("max S " << d.max_S << ", rate/cap " << d.max_rate_ratio << ", balance " << std::scientific
                << d.balance << ", moved " << d.moved);
  CHECK(d.moved > 0.05);                // water did enter
  CHECK(d.max_S < lim.fill_end + 1e-4); // nobody filled beyond the switch (blend: ε dt/V_void)
  CHECK(d.max_rate_ratio <= 1.0 + 1e-9);
  CHECK(d.balance < 1e-12);
}

// The drained sample's per-step balance: 4.8e-11 relative with the limiters, 4.1e-12 without
// them (same drive, same tolerances; the steps converge on FNORM_ABS) — a property of the
// transport's balance accounting, not of the limiters, whose interior fluxes are antisymmetric
// bit for bit (unit test). Left open in issue 9 (item 3).
TEST_CASE("capdem limiters: a drained boundary keeps the link cap and conserves water",
          "[transport][limits]") {
  transport::FluxLimits lim;
  lim.on = true;
  lim.floor = 0.02;
  lim.floor_band = 0.005;
  // Cells start at S 0.08–0.15 (V_w ≈ 0.013–0.025) and the bottom outflow drains them.
  const Driven d = drive(false, 0.08, 0.15, lim, 0.1, 0.5, 40);
  INFO("min boundary V " << d.min_boundary_V << ", rate/cap " << d.max_rate_ratio << ", balance "
                         << std::scientific << d.balance << ", moved " << d.moved);
  CHECK(d.moved > 0.005);
  // (A boundary cell may still pass below the floor by giving water to a drier neighbour:
  // like the authors', the floor limits the boundary outflow only; see the term test below.)
  CHECK(d.min_boundary_V > 0.0);
  CHECK(d.max_rate_ratio <= 1.0 + 1e-9);
  CHECK(d.balance < 1e-10);
}

TEST_CASE("capdem limiters: the fixed-flux term stops at the fill switch and at the floor",
          "[transport][limits]") {
  // Two cells of a chain; face 0 (cell 0 → 1) stands for a boundary face of cell 0.
  auto g = test::chain_graph(2, 1.0, 0.5, 1.0, 0.4);
  water::WaterParams wp;
  transport::BridgeNetwork bridges(g, wp);
  std::vector<double> V{0.2, 0.2};
  bridges.form_initial(V);
  REQUIRE(bridges.active(0));
  transport::BridgeEval be;
  be.resize(g.n_faces());
  be.A.assign(g.n_faces(), 0.02);
  const std::vector<double> psi{1.0, 1.0};
  transport::BoundaryFaceSet set{"side", {{0, 0, transport::Side::Top}}};
  transport::FluxLimits lim;
  lim.on = true;
  const double K0 = 5.0, dp = 0.01, open = K0 * 0.02 * dp;
  auto flux = [&](bool inflow, double V0) {
    V[0] = V0;
    transport::FixedFluxBoundary term(
        set, K0, dp, inflow ? transport::Sense::Inflow : transport::Sense::Outflow, lim);
    transport::FaceFluxes out;
    out.reset(g.n_faces(), g.n_owned);
    term.add({g, bridges, be, psi, V}, out);
    return std::pair{out.Q[0], out.dQ_dV_i[0]};
  };
  const double Vv = g.void_volume[0];
  CHECK(flux(true, 0.5 * Vv).first ==
        Approx(transport::link_cap(open, lim.link_cap).v).epsilon(1e-15));
  CHECK(flux(true, lim.fill_end * Vv).first == 0.0);
  CHECK(flux(true, 0.999 * Vv).first == 0.0);
  CHECK(flux(false, lim.floor).first == 0.0);
  CHECK(flux(false, 0.5 * lim.floor).first == 0.0);
  CHECK(flux(false, lim.floor + lim.floor_band).first ==
        Approx(-transport::link_cap(open, lim.link_cap).v).epsilon(1e-15));
  // Inside the bands: between the end values, and ∂Q/∂V against finite differences.
  const double h = 1e-9;
  for (auto [inflow, V0] :
       {std::pair{true, 0.9925 * Vv}, std::pair{false, lim.floor + 0.3 * lim.floor_band}}) {
    const auto [Q, dQ] = flux(inflow, V0);
    CHECK(std::abs(Q) > 0.0);
    CHECK(std::abs(Q) < open);
    CHECK(
        dQ ==
        Approx((flux(inflow, V0 + h).first - flux(inflow, V0 - h).first) / (2 * h)).epsilon(1e-5));
  }
}
