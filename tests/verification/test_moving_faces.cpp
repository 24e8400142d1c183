// The coupled mechanics moves the graph's face distances with the grains between
// tessellations (FlowProblem::refresh_face_geometry): the bridges' gaps, forces and the
// suction follow the new distances, a pair pulled past its rupture distance loses its bridge
// as at an accepted step, water is untouched, and unchanged distances change nothing.
#include <catch2/catch.hpp>

#include <memory>
#include <vector>

#include "support/flow_helpers.hpp"
#include "support/test_graphs.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"

using namespace wetpack;

TEST_CASE("faces moved with the grains: gaps, forces, suction and ruptures follow",
          "[transport][mech][verification]") {
  geometry::Box box;
  auto graph = std::make_shared<geometry::CellGraph>(test::lattice_graph(4, 4, 5, 17, box));
  geometry::CellGraph& g = *graph;
  water::WaterParams wp;
  transport::TransportParams tp;
  transport::FlowProblem flow(MPI_COMM_SELF, std::shared_ptr<const geometry::CellGraph>(graph), wp,
                              tp);
  flow.set_water(test::random_saturation_water(g, 0.3, 0.7, 3), true);
  const transport::SampleState s0 = flow.sample_state();
  REQUIRE(s0.bridges > 0);

  // Unchanged distances: nothing changes, bit for bit.
  CHECK(flow.refresh_face_geometry() == 0);
  const transport::SampleState s1 = flow.sample_state();
  CHECK(s1.psi == s0.psi);
  CHECK(s1.bridges == s0.bridges);

  // A bridge between two owned cells, seen from both (f from i, m from j).
  int f = -1, m = -1;
  for (std::size_t i = 0; i < g.n_owned && f < 0; ++i)
    for (int k = g.face_begin[i]; k < g.face_begin[i + 1] && f < 0; ++k) {
      const int j = g.face_cell[k];
      if (!flow.bridges().active(k) || static_cast<std::size_t>(j) >= g.n_owned ||
          j == static_cast<int>(i))
        continue;
      for (int q = g.face_begin[j]; q < g.face_begin[j + 1]; ++q)
        if (g.face_cell[q] == static_cast<int>(i)) {
          f = k;
          m = q;
        }
    }
  REQUIRE(f >= 0);
  const std::size_t i = [&] {
    std::size_t c = 0;
    while (!(g.face_begin[c] <= f && f < g.face_begin[c + 1]))
      ++c;
    return c;
  }();
  const double Ri = g.radius[i], Rj = g.radius[g.face_cell[f]];
  const double gap0 = flow.bridges().gap(f), F0 = flow.committed_bridges().F[f];
  const double V = flow.committed_bridges().V[f], theta = flow.committed_bridges().theta[f];
  const double water0 = s0.water;

  // Apart by 0.01: still bridged (below the rupture distance), the gap follows exactly, the
  // force is the law's at the new gap and weaker, and the suction changes with it.
  const double delta = 0.01;
  REQUIRE_FALSE(water::ruptures(wp.rupture, gap0 + delta, V, theta, Ri, Rj));
  g.face_distance[f] += delta;
  g.face_distance[m] += delta;
  CHECK(flow.refresh_face_geometry() == 0);
  CHECK(flow.bridges().gap(f) == g.face_distance[f] - Ri - Rj);
  CHECK(flow.bridges().gap(m) == flow.bridges().gap(f));
  const double F1 = flow.committed_bridges().F[f];
  CHECK(F1 == Approx(water::bridge_force(wp.law, Ri, Rj, gap0 + delta, V, wp.gamma, theta).F)
                  .epsilon(1e-12));
  CHECK(F1 < F0);
  CHECK(flow.committed_bridges().F[m] == F1);
  CHECK(flow.committed_bridges().V[f] == V); // the water and the bridge volume stay
  const transport::SampleState s2 = flow.sample_state();
  CHECK(s2.psi != s0.psi);
  CHECK(s2.water == water0);

  // Apart past the rupture distance: the bridge ruptures on both faces, as at an accepted step.
  g.face_distance[f] += 0.5;
  g.face_distance[m] += 0.5;
  REQUIRE(water::ruptures(wp.rupture, g.face_distance[f] - Ri - Rj, V, theta, Ri, Rj));
  CHECK(flow.refresh_face_geometry() == 2);
  CHECK_FALSE(flow.bridges().active(f));
  CHECK_FALSE(flow.bridges().active(m));
  CHECK(flow.committed_bridges().F[f] == 0.0);
  const transport::SampleState s3 = flow.sample_state();
  CHECK(s3.bridges == s0.bridges - 1);
  CHECK(s3.water == water0);

  // Back at the tessellation's distance: the pair is close enough to form a bridge again
  // (at θ_min), as an accepted step would form it.
  g.face_distance[f] -= 0.5 + delta;
  g.face_distance[m] -= 0.5 + delta;
  const int formed = flow.refresh_face_geometry();
  CHECK(formed == 2);
  CHECK(flow.bridges().active(f));
  CHECK(flow.bridges().committed_theta(f) == wp.theta_min);
}
