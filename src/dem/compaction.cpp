// Growth-then-relax packing protocol (see compaction.hpp).
#include "wetpack/dem/compaction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::dem {

std::pair<std::int64_t, std::int64_t> compaction_budgets(const CompactionParams& c,
                                                         std::int64_t n_grains) {
  const double scale = std::max(1.0, std::cbrt(static_cast<double>(n_grains) / 2500.0));
  return {c.max_steps > 0 ? c.max_steps : static_cast<std::int64_t>(std::ceil(400000 * scale)),
          c.stall_steps > 0 ? c.stall_steps : static_cast<std::int64_t>(std::ceil(50000 * scale))};
}

CompactionReport compact(Particles& p, parallel::SlabDecomposition& decomp, const DemParams& dem,
                         const CompactionParams& c) {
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
  const auto [max_steps, stall_steps] = compaction_budgets(c, solver.stats(p).n_grains);

  // 1. Growth, frictionless.
  double s = s0;
  std::int64_t steps = 0;
  bool paused = false;
  while (s < s_final) {
    for (int k = 0; k < c.check_interval && s < s_final; ++k) {
      if (!paused)
        s = std::min(s_final, s + c.growth_rate * solver.dt());
      solver.set_radius_scale(s);
      solver.step(p);
      ++steps;
    }
    paused = solver.stats(p).max_overlap > c.overlap_limit;
    if (steps > max_steps)
      throw RunError("compaction growth did not finish in max_steps");
  }
  rep.steps_growth = steps;

  // 2. Relaxation with friction.
  solver.set_tangential(dem.contact.tangential == TangentialModel::none ? TangentialModel::none
                                                                        : TangentialModel::spring);
  solver.set_friction(c.friction);
  DemStats st = solver.stats(p);
  std::int64_t next_quench = stall_steps;
  while (st.kinetic_energy_per_grain() >= c.ke_threshold) {
    if (rep.steps_relax >= next_quench) {
      // Not settled: stop every grain (local and exact, so rank-independent) and go on.
      for (std::size_t i = 0; i < p.n_owned; ++i)
        p.v[i] = p.omega[i] = Vec3{};
      ++rep.quenches;
      next_quench += std::max<std::int64_t>(c.check_interval, stall_steps / 5);
    }
    solver.run(p, c.check_interval);
    steps += c.check_interval;
    rep.steps_relax += c.check_interval;
    st = solver.stats(p);
    if (steps > max_steps) {
      std::ostringstream msg;
      msg << "compaction relaxation did not reach kinetic energy per grain " << c.ke_threshold
          << " in " << max_steps << " steps (now " << st.kinetic_energy_per_grain() << ", after "
          << rep.quenches << " quenches)";
      throw RunError(msg.str());
    }
  }
  // Bake the final scale into the radii.
  for (std::size_t i = 0; i < p.size(); ++i)
    p.radius[i] *= s_final;
  rep.porosity = 1.0 - s_final * s_final * s_final * v_solid / box.volume();
  rep.radius_scale = s_final;
  rep.coordination = st.coordination;
  rep.coordination_no_rattlers = st.coordination_no_rattlers;
  rep.max_overlap = st.max_overlap;
  rep.ke_per_grain = st.kinetic_energy_per_grain();
  rep.time = static_cast<double>(steps) * solver.dt();
  return rep;
}

} // namespace wetpack::dem
