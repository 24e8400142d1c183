// Verification of the packing protocol (compaction.hpp) on a reduced sample: 300 grains,
// radii uniform in [0.475, 0.525], box 5 x 5 x ~10 sized for porosity 0.37 (MODEL.md §1, §6).
// Checks: porosity within ±0.003 of the target, small overlaps, kinetic energy decayed, a
// frictional coordination number, and determinism for a seed.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>
#include <numbers>

#include "wetpack/dem/compaction.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {
struct Packed {
  Particles p;
  CompactionReport report;
};

Packed pack(std::uint64_t seed) {
  InsertionParams ip;
  ip.n_grains = 300;
  ip.seed = seed;
  const double a = ip.radius_min, b = ip.radius_max;
  const double v_grain =
      4.0 / 3.0 * std::numbers::pi * (b * b * b * b - a * a * a * a) / (4 * (b - a));
  const geometry::Box box{{5.0, 5.0, 300 * v_grain / (1.0 - 0.37) / 25.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  Packed out;
  const InsertionResult ins = random_insertion(ip, decomp, out.p);
  DemParams dp;
  dp.global_damping = 0.1;
  CompactionParams cp;
  cp.initial_radius_scale = ins.radius_scale;
  out.report = compact(out.p, decomp, dp, cp);
  return out;
}
} // namespace

TEST_CASE("Compaction of 300 grains reaches porosity 0.37 at rest, deterministically",
          "[dem][compaction][verification]") {
  const Packed a = pack(3);
  const CompactionReport& r = a.report;
  INFO("porosity " << r.porosity << " Z " << r.coordination << " overlap " << r.max_overlap
                   << " steps " << r.steps_growth << " + " << r.steps_relax);
  CHECK(a.p.n_owned == 300);
  CHECK(std::abs(r.porosity - 0.37) <= 0.003);
  // The nominal porosity is also what the final radii give.
  double v = 0.0;
  for (std::size_t i = 0; i < a.p.n_owned; ++i)
    v += 4.0 / 3.0 * M_PI * std::pow(a.p.radius[i], 3);
  const double lz = 300 * 4.0 / 3.0 * M_PI * (std::pow(0.525, 4) - std::pow(0.475, 4)) / 0.2 /
                    (1.0 - 0.37) / 25.0;
  CHECK(1.0 - v / (25.0 * lz) == Approx(0.37).margin(0.003));
  CHECK(r.max_overlap < 0.01); // ≤ 1 % of a diameter
  CHECK(r.ke_per_grain < 1e-9);
  CHECK(r.coordination > 4.0); // mechanically stable frictional packing
  CHECK(r.coordination < 7.0);
  CHECK(r.steps_relax > 0);

  const Packed b = pack(3);
  REQUIRE(b.p.n_owned == a.p.n_owned);
  bool identical = true;
  for (std::size_t i = 0; i < a.p.n_owned; ++i)
    identical = identical && a.p.id[i] == b.p.id[i] && a.p.x[i].x == b.p.x[i].x &&
                a.p.x[i].y == b.p.x[i].y && a.p.x[i].z == b.p.x[i].z;
  CHECK(identical);
  const Packed c = pack(4);
  CHECK(c.p.x[0].x != a.p.x[0].x);
}
