// Verification of the loose packing protocol (compaction.hpp, PackingProtocol::loose) on a
// reduced sample: 300 grains, radii uniform in [0.475, 0.525], box 5 x 5 x ~10 sized for the
// dense protocol's porosity 0.37. Growth with friction μ = 0.5 jams well before random close
// packing, and rolling resistance (μ_r = 0.1) looser still (frictional random loose packing,
// Silbert 2010 Soft Matter 6:2918: φ ≈ 0.55–0.59 for μ ≥ 0.5, i.e. porosity 0.41–0.45;
// rolling resistance lowers φ further, Jerier et al. 2011 Granul. Matter 13:37). Checks:
// the loose packings jam (growth stopped before the target), are at rest with small overlaps,
// are mechanically stable (coordination of the non-rattlers ≥ 4), and have a porosity above
// the dense one by ≥ 0.03 and a coordination below it by ≥ 0.5; rolling resistance loosens
// the packing further.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>
#include <numbers>

#include "wetpack/dem/compaction.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

CompactionReport pack(PackingProtocol protocol, RollingModel rolling) {
  InsertionParams ip;
  ip.n_grains = 300;
  ip.seed = 5;
  const double a = ip.radius_min, b = ip.radius_max;
  const double v_grain =
      4.0 / 3.0 * std::numbers::pi * (b * b * b * b - a * a * a * a) / (4 * (b - a));
  const geometry::Box box{{5.0, 5.0, 300 * v_grain / (1.0 - 0.37) / 25.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  Particles p;
  const InsertionResult ins = random_insertion(ip, decomp, p);
  DemParams dp;
  dp.global_damping = 0.1;
  dp.contact.rolling = rolling;
  dp.contact.rolling_friction = 0.1;
  CompactionParams cp;
  cp.protocol = protocol;
  cp.initial_radius_scale = ins.radius_scale;
  cp.growth_rate = 2e-3;  // as -dem_growth_rate's default
  cp.stall_steps = 10000; // rattlers: quench sooner than the default (keeps the test short)
  return compact(p, decomp, dp, cp);
}

} // namespace

TEST_CASE("Loose packing protocol: jams above the dense porosity, with fewer contacts",
          "[dem][compaction][packing][verification]") {
  const CompactionReport dense = pack(PackingProtocol::dense, RollingModel::none);
  const CompactionReport loose = pack(PackingProtocol::loose, RollingModel::none);
  const CompactionReport rolled = pack(PackingProtocol::loose, RollingModel::spring);
  INFO("dense: porosity " << dense.porosity << ", Z " << dense.coordination);
  INFO("loose: porosity " << loose.porosity << ", Z " << loose.coordination << ", Z_nr "
                          << loose.coordination_no_rattlers << ", steps " << loose.steps_growth
                          << " + " << loose.steps_relax);
  INFO("loose + rolling: porosity " << rolled.porosity << ", Z " << rolled.coordination << ", Z_nr "
                                    << rolled.coordination_no_rattlers);
  CHECK(!dense.jammed);
  CHECK(dense.porosity == Approx(0.37).margin(0.003));
  for (const CompactionReport* r : {&loose, &rolled}) {
    CHECK(r->jammed);
    CHECK(r->radius_scale < r->target_radius_scale);
    CHECK(r->porosity > dense.porosity + 0.03);
    CHECK(r->porosity < 0.55);
    CHECK(r->coordination < dense.coordination - 0.5);
    CHECK(r->coordination_no_rattlers >= 4.0); // load-bearing, not a loose gas of grains
    CHECK(r->max_overlap < 0.01);
    CHECK(r->ke_per_grain < 1e-9);
  }
  CHECK(rolled.porosity > loose.porosity + 0.01);
  CHECK(rolled.coordination < loose.coordination);
}
