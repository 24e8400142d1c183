// Growth-then-relax packing protocol (see compaction.hpp).
#include "wetpack/dem/compaction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::dem {

CompactionReport compact(Particles& p, parallel::SlabDecomposition& decomp,
                         const DemParams& dem, const CompactionParams& c) {
  if (!(c.target_porosity > 0.2 && c.target_porosity < 1.0))
    throw InputError("target porosity must be in (0.2, 1)");
  if (!(c.initial_radius_scale > 0.0) || !(c.growth_rate > 0.0) || c.check_interval < 1)
    throw InputError("compaction needs s0 > 0, a positive growth rate and check interval");
  const geometry::Box& box = decomp.box();
  std::vector<double> volume(p.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i)
    volume[i] = 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[i], 3);
  const double v_solid = parallel::reproducible_sum(decomp.comm(), volume);
  const double s_final = std::cbrt((1.0 - c.target_porosity) * box.volume() / v_solid);
  const double s0 = std::min(c.initial_radius_scale, s_final);

  DemParams growth_params = dem;
  growth_params.contact.tangential = TangentialModel::none;
  DemSolver solver(box, decomp, growth_params);
  solver.set_radius_scale(s0);
  solver.setup(p);
  CompactionReport rep;
  rep.dt = solver.dt();

  // 1. Growth, frictionless.
  double s = s0;
  std::int64_t steps = 0;
  bool paused = false;
  while (s < s_final) {
    for (int k = 0; k < c.check_interval && s < s_final; ++k) {
      if (!paused) s = std::min(s_final, s + c.growth_rate * solver.dt());
      solver.set_radius_scale(s);
      solver.step(p);
      ++steps;
    }
    paused = solver.stats(p).max_overlap > c.overlap_limit;
    if (steps > c.max_steps) throw RunError("compaction growth did not finish in max_steps");
  }
  rep.steps_growth = steps;

  // 2. Relaxation with friction.
  solver.set_tangential(dem.contact.tangential == TangentialModel::none ? TangentialModel::none
                                                                        : TangentialModel::spring);
  solver.set_friction(c.friction);
  DemStats st = solver.stats(p);
  while (st.kinetic_energy_per_grain() >= c.ke_threshold) {
    solver.run(p, c.check_interval);
    steps += c.check_interval;
    rep.steps_relax += c.check_interval;
    st = solver.stats(p);
    if (steps > c.max_steps) {
      std::ostringstream msg;
      msg << "compaction relaxation did not reach kinetic energy per grain " << c.ke_threshold
          << " in " << c.max_steps << " steps (now " << st.kinetic_energy_per_grain() << ")";
      throw RunError(msg.str());
    }
  }
  // Bake the final scale into the radii.
  for (std::size_t i = 0; i < p.size(); ++i) p.radius[i] *= s_final;
  rep.porosity = 1.0 - s_final * s_final * s_final * v_solid / box.volume();
  rep.radius_scale = s_final;
  rep.coordination = st.coordination;
  rep.coordination_no_rattlers = st.coordination_no_rattlers;
  rep.max_overlap = st.max_overlap;
  rep.ke_per_grain = st.kinetic_energy_per_grain();
  rep.time = static_cast<double>(steps) * solver.dt();
  return rep;
}

}  // namespace wetpack::dem
