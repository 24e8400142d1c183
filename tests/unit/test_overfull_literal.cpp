// Overfull cells under the authors' literal pass (-mech_overfill keep, -transport_limit_literal):
// a cell holding more water than its void (moving grains shrank it) keeps it; its pressures
// read S clamped at the fill end (the authors' code clamps S at 0.995 for them), so its air
// pressure is eq. (4) at 0.995; the pass takes water back from it and never gives it any, and
// the sample's water changes only by what crossed the boundary. Without allow_overfull such a
// state is outside the domain and the explicit step refuses it.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "support/slab_lattice.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/water/entrapped_air.hpp"

using namespace wetpack;

namespace {

struct Overfull {
  std::shared_ptr<const geometry::CellGraph> g;
  water::WaterParams wp;
  transport::TransportParams tp;
  std::vector<double> V;
  std::size_t k = 0; ///< the overfull cell (an interior one, far from top and bottom)
};

Overfull overfull_start() {
  Overfull o;
  o.g = test::tessellate_lattice(PETSC_COMM_WORLD, test::lattice_box(), 0.0);
  o.wp.s_rc = 0.95;
  o.wp.angle_driver = water::AngleDriver::Pair;
  o.tp.scheme = "explicit";
  o.tp.limits.literal = true;
  o.tp.limits.on = false;
  const geometry::CellGraph& g = *o.g;
  o.V.resize(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    o.V[i] = (0.3 + 0.4 * geometry::unit_real(
                              geometry::splitmix64(static_cast<std::uint64_t>(g.gid[i]) + 7))) *
             g.void_volume[i];
  // A cell of the middle layer, its neighbours at most 0.7 full: they all pull water from it.
  const std::int64_t mid = (static_cast<std::int64_t>(test::NZ / 2) * test::NY + 2) * test::NX + 2;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    if (g.gid[i] == mid)
      o.k = i;
  REQUIRE(g.gid[o.k] == mid);
  o.V[o.k] = 1.02 * g.void_volume[o.k];
  return o;
}

void load(transport::FlowProblem& flow, const Overfull& o) {
  flow.set_water(o.V, true);
  transport::Loading L;
  L.mode = transport::Loading::Mode::FixedFlux;
  L.delta_p = 0.01;
  flow.set_loading(L);
}

double total(const transport::FlowProblem& flow) {
  const transport::TransportState s = flow.state();
  double sum = 0.0;
  for (const double v : s.water)
    sum += v;
  return sum;
}

} // namespace

TEST_CASE("overfull cells under the literal pass keep their water and drain",
          "[transport][literal][overfull]") {
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  REQUIRE(size == 1); // the literal pass is one rank's (the serial suite)
  const Overfull o = overfull_start();
  const double cap = 0.995 * o.g->void_volume[o.k];

  SECTION("refused unless allowed") {
    transport::FlowProblem flow(PETSC_COMM_WORLD, *o.g, o.wp, o.tp);
    load(flow, o);
    const auto r = flow.try_explicit_step(0.003);
    CHECK_FALSE(r.converged);
    CHECK(r.reason == "STATE_OUTSIDE_(0,1)");
  }

  SECTION("allowed: pressures at S = 0.995, water taken back, the balance closes") {
    transport::FlowProblem flow(PETSC_COMM_WORLD, *o.g, o.wp, o.tp);
    flow.allow_overfull();
    load(flow, o);
    std::vector<double> S, psi, du;
    flow.cell_fields(S, psi, du);
    CHECK(S[o.k] == Approx(1.02).epsilon(1e-15)); // the state is not clamped
    const double du_clamped = water::entrapped_air_pressure(0.995, 0.95, 0.01).du;
    CHECK(du_clamped == Approx(0.01 * 0.045 / 0.005).epsilon(1e-12));
    CHECK(du[o.k] == Approx(du_clamped).epsilon(1e-12));
    CHECK(std::isfinite(psi[o.k]));
    const double start = total(flow);
    double in = 0.0, Vk = o.V[o.k];
    for (int n = 0; n < 200; ++n) {
      const auto r = flow.try_explicit_step(0.003);
      REQUIRE(r.converged);
      in += r.boundary_in;
      flow.accept();
      const double now = flow.state().water[o.k];
      if (Vk > cap)
        CHECK(now <= Vk); // never given water while above its cap
      Vk = now;
    }
    CHECK(Vk < o.V[o.k]); // its neighbours took some back
    CHECK(std::abs(total(flow) - start - in) <= 1e-13 * start);
    flow.cell_fields(S, psi, du);
    if (S[o.k] > 0.995)
      CHECK(du[o.k] == Approx(du_clamped).epsilon(1e-12));
  }
}

TEST_CASE("allow_overfull needs the literal pass", "[transport][literal][overfull]") {
  Overfull o = overfull_start();
  o.tp.limits.literal = false;
  transport::FlowProblem flow(PETSC_COMM_WORLD, *o.g, o.wp, o.tp);
  CHECK_THROWS_AS(flow.allow_overfull(), RunError);
}
