// Pair-once contact evaluation (DemSolver::compute_forces): a pair of owned grains without a
// periodic image is evaluated by its lower index only, and its mirror entry is written
// negated. Every expression of a contact is odd or even under i <-> j in IEEE arithmetic, so
// this must give the same bits as each side evaluating its own entry, step after step, with
// growing radii, damping, tangential springs that slide, periodic images in x and y, z
// ghosts, rebuilds that wrap grains across the box (a pair seen through an image until then
// carries two slightly different springs, which the mirror must keep evolving on its own),
// and with the moment laws (which keep both sides) switched on; at every vector width the
// force loop has here (scalar, SSE2, AVX2, and AVX-512F for the normal part), whose lanes
// must each be the scalar arithmetic.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b, std::size_t n) {
  return std::memcmp(a.data(), b.data(), n * sizeof(Vec3)) == 0;
}

struct Run {
  Particles p;
  DemSolver solver;
  Run(const geometry::Box& box, parallel::Decomposition& decomp, const DemParams& dp,
      const Particles& start, bool once, int width)
      : p(start), solver(box, decomp, dp) {
    solver.set_pair_once(once);
    solver.set_vector_width(width);
  }
};

} // namespace

TEST_CASE("pair-once contact evaluation is bit-identical to evaluating both sides",
          "[dem][verification]") {
  // The reference: both sides, one contact at a time (the plain scalar loop). Against it:
  // pair-once at the widest vector width here, and (below) at every narrower one.
  const int width = GENERATE(1, 2, 4, 8);
  if (width > DemSolver::max_vector_width())
    return; // this CPU (or build) has no such width
  const geometry::Box box{{5.0, 4.0, 10.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  InsertionParams ip;
  ip.n_grains = 250;
  ip.solid_fraction = 0.3;
  ip.seed = 4;
  Particles start;
  const InsertionResult ins = random_insertion(ip, decomp, start);
  for (std::size_t i = 0; i < start.n_owned; ++i) { // fast grains: sliding and wrapping
    const double a = std::sin(12.9898 * start.id[i]) * 43758.5453, u = a - std::floor(a);
    start.v[i] = {1.5 * std::cos(6.2832 * u), 1.5 * std::sin(6.2832 * u), u - 0.5};
    start.omega[i] = {u - 0.5, 0.3 * u, 0.2};
  }
  DemParams dp;
  dp.global_damping = 0.02;
  dp.contact.restitution = 0.7;
  dp.contact.friction = 0.3;
  Run once(box, decomp, dp, start, true, width), both(box, decomp, dp, start, false, 1);
  REQUIRE(once.solver.vector_width() == width);
  INFO("vector width " << width << " (widest here " << DemSolver::max_vector_width() << ")");
  double s = ins.radius_scale;
  for (Run* r : {&once, &both}) {
    r->solver.set_radius_scale(s);
    r->solver.setup(r->p);
  }
  auto step_both = [&](int n_steps, bool grow) {
    for (int k = 0; k < n_steps; ++k) {
      if (grow)
        s *= 1.0005;
      for (Run* r : {&once, &both}) {
        r->solver.set_radius_scale(s);
        r->solver.step(r->p);
      }
      REQUIRE(once.p.n_owned == both.p.n_owned);
      const std::size_t n = once.p.n_owned;
      REQUIRE(same_bits(once.p.x, both.p.x, n));
      REQUIRE(same_bits(once.p.v, both.p.v, n));
      REQUIRE(same_bits(once.p.omega, both.p.omega, n));
      REQUIRE(same_bits(once.p.force, both.p.force, n));
      REQUIRE(same_bits(once.p.torque, both.p.torque, n));
    }
  };
  step_both(600, true); // to a dense frictional packing
  const DemSolver::ContactCounts& c1 = once.solver.contact_counts();
  const DemSolver::ContactCounts& c2 = both.solver.contact_counts();
  INFO("touching " << c1.touching << ", evaluated " << c1.evaluated
                   << " (both sides: " << c2.evaluated << "), mirrors with their own spring "
                   << c1.own_mirror_springs << ", rebuilds " << once.solver.n_rebuilds());
  CHECK(c1.touching == c2.touching);
  CHECK(c2.evaluated == c2.touching);
  CHECK(c1.touching > 100000);
  // most pairs are evaluated once: the image pairs (x and y) and ghost pairs (z) stay two-sided
  CHECK(c1.evaluated < 0.7 * c1.touching);
  CHECK(once.solver.n_rebuilds() > 5);
  CHECK(c1.own_mirror_springs > 0); // the diverged-spring branch ran
  CHECK(c2.own_mirror_springs == 0);

  // The moment laws keep both sides (their histories are per side): still the same bits.
  for (Run* r : {&once, &both}) {
    r->solver.set_rolling(RollingModel::spring);
    r->solver.set_twisting(TwistingModel::marshall);
  }
  const std::int64_t evaluated = c1.evaluated, touching = c1.touching;
  step_both(100, false);
  CHECK(c1.evaluated - evaluated == c1.touching - touching);
  for (Run* r : {&once, &both}) {
    r->solver.set_rolling(RollingModel::none);
    r->solver.set_twisting(TwistingModel::none);
  }
  step_both(100, false); // and pair-once again after them
  CHECK(c1.evaluated < c1.touching);
}
