// The face-based air force of -mech_air_force faces (mech::face_air_forces): each Voronoi face
// (i,j) pushes grain i away from j by ½(Δu_i + Δu_j) A_ij. A uniform excess air pressure
// exerts no net force on a grain in its closed radical cell (Σ_f A_f n_f = 0), the forces of
// a pair are opposite so they sum to zero over the sample, and no cell above S_rc means no
// force at all.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "support/flow_helpers.hpp"
#include "support/test_graphs.hpp"
#include "wetpack/mech/coupling.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/water/entrapped_air.hpp"

using namespace wetpack;

TEST_CASE("face-based air force: zero for uniform air pressure, sums to zero, off below S_rc",
          "[mech][verification]") {
  geometry::Box box;
  const auto g = test::lattice_graph(4, 4, 5, 23, box, 1.06, 0.05);
  water::WaterParams wp;
  wp.s_rc = 0.95;
  transport::TransportParams tp;
  transport::FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  const auto uniform = [&](double S) {
    std::vector<double> V(g.n_owned);
    for (std::size_t i = 0; i < g.n_owned; ++i)
      V[i] = S * g.void_volume[i];
    flow.set_water(V, true);
  };
  // The scale of one cell's face pressure: Δu times the cell's face area.
  double area_max = 0.0;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    double a = 0.0;
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
      a += g.face_area[static_cast<std::size_t>(f)];
    area_max = std::max(area_max, a);
  }

  SECTION("uniform S above S_rc: every grain's net force vanishes") {
    uniform(0.97);
    const double du = water::entrapped_air_pressure(0.97, wp.s_rc, wp.u_a).du;
    REQUIRE(du > 0.0);
    double worst = 0.0;
    for (const Vec3& F : mech::face_air_forces(flow))
      worst = std::max(worst, norm(F));
    CHECK(worst <= 1e-12 * du * area_max);
  }
  SECTION("every S below S_rc: no force") {
    uniform(0.9);
    for (const Vec3& F : mech::face_air_forces(flow))
      CHECK(norm(F) == 0.0);
  }
  SECTION("random S above S_rc: forces of the grains sum to zero, single ones do not") {
    flow.set_water(test::random_saturation_water(g, 0.955, 0.99, 29), true);
    Vec3 total{};
    double largest = 0.0, sum_abs = 0.0;
    for (const Vec3& F : mech::face_air_forces(flow)) {
      total += F;
      largest = std::max(largest, norm(F));
      sum_abs += norm(F);
    }
    const double du_min = water::entrapped_air_pressure(0.955, wp.s_rc, wp.u_a).du;
    CHECK(largest > 0.1 * du_min); // pressure differences across faces push the grains
    CHECK(norm(total) <= 1e-12 * sum_abs);
  }
}
