// Growth-then-relax packing protocol (see compaction.hpp).
#include "wetpack/dem/compaction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/core/sphere.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::dem {

PackingProtocol packing_protocol_from_name(std::string_view name) {
  if (name == "dense")
    return PackingProtocol::dense;
  if (name == "loose")
    return PackingProtocol::loose;
  throw InputError("unknown packing protocol '" + std::string(name) + "' (valid: dense, loose)");
}

std::string to_string(PackingProtocol p) {
  return p == PackingProtocol::dense ? "dense" : "loose";
}

std::pair<std::int64_t, std::int64_t> compaction_budgets(const CompactionParams& c,
                                                         std::int64_t n_grains) {
  const double scale = std::max(1.0, std::cbrt(static_cast<double>(n_grains) / 2500.0));
  return {c.max_steps > 0 ? c.max_steps : static_cast<std::int64_t>(std::ceil(400000 * scale)),
          c.stall_steps > 0 ? c.stall_steps : static_cast<std::int64_t>(std::ceil(50000 * scale))};
}

namespace {

void check_compaction_params(const CompactionParams& c) {
  if (!(c.target_porosity > 0.2 && c.target_porosity < 1.0))
    throw InputError("target porosity must be in (0.2, 1)");
  if (!(c.initial_radius_scale > 0.0) || !(c.growth_rate > 0.0) || c.check_interval < 1)
    throw InputError("compaction needs s0 > 0, a positive growth rate and check interval");
  if (c.protocol == PackingProtocol::loose &&
      (c.jam_checks < 1 || !(c.jam_relax >= 0.0 && c.jam_relax < 1.0)))
    throw InputError("the loose packing protocol needs jam_checks >= 1 and jam_relax in [0, 1)");
}

/// Phase 1: the radius scale grows from s0 to s_final, frictionless (dense) or frictional
/// (loose: until jammed, then rep.jammed). Returns the scale reached; `steps` counts on.
double grow(DemSolver& solver, Particles& p, const CompactionParams& c, double s0, double s_final,
            std::int64_t max_steps, std::int64_t& steps, CompactionReport& rep) {
  const bool loose = c.protocol == PackingProtocol::loose;
  double s = s0;
  bool paused = false;
  int paused_checks = 0;     // loose: consecutive paused checks with the overlap held
  double held_overlap = 0.0; // loose: largest max δ over those checks
  while (s < s_final && !rep.jammed) {
    for (int k = 0; k < c.check_interval && s < s_final; ++k) {
      if (!paused)
        s = std::min(s_final, s + c.growth_rate * solver.dt());
      solver.set_radius_scale(s);
      solver.step(p);
      ++steps;
    }
    const DemStats gs = solver.stats(p);
    paused = gs.max_overlap > c.overlap_limit;
    if (loose) {
      // Jammed: the growth stays paused and the largest overlap does not relax, i.e. a
      // load-bearing network holds it (a pause that the grains' motion undoes is not counted).
      if (!paused || gs.max_overlap < (1.0 - c.jam_relax) * held_overlap) {
        paused_checks = paused ? 1 : 0;
        held_overlap = gs.max_overlap;
      } else {
        ++paused_checks;
        held_overlap = std::max(held_overlap, gs.max_overlap);
      }
      rep.jammed = paused_checks >= c.jam_checks && s < s_final;
    }
    if (steps > max_steps)
      throw RunError("compaction growth did not finish in max_steps");
  }
  return s;
}

/// Phase 2: relaxation with friction until the kinetic energy per grain is below the threshold,
/// quenching a sample that does not settle. Returns the final statistics; `steps` counts on.
DemStats relax(DemSolver& solver, Particles& p, const CompactionParams& c, std::int64_t max_steps,
               std::int64_t stall_steps, std::int64_t& steps, CompactionReport& rep) {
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
  return st;
}

} // namespace

CompactionReport compact(Particles& p, parallel::Decomposition& decomp, const DemParams& dem,
                         const CompactionParams& c) {
  check_compaction_params(c);
  const bool loose = c.protocol == PackingProtocol::loose;
  const TangentialModel relax_tangential = dem.contact.tangential == TangentialModel::none
                                               ? TangentialModel::none
                                               : TangentialModel::spring;
  const geometry::Box& box = decomp.box();
  std::vector<double> volume(p.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i)
    volume[i] = sphere_volume(p.radius[i]);
  const double v_solid = parallel::reproducible_sum(decomp.comm(), volume);
  const double s_final = std::cbrt((1.0 - c.target_porosity) * box.volume() / v_solid);
  const double s0 = std::min(c.initial_radius_scale, s_final);

  DemParams growth_params = dem;
  growth_params.contact.tangential = TangentialModel::none;
  if (loose) {
    growth_params.contact.tangential = relax_tangential;
    growth_params.contact.friction = c.friction;
  }
  DemSolver solver(box, decomp, growth_params);
  if (!loose) {
    solver.set_rolling(RollingModel::none);
    solver.set_twisting(TwistingModel::none);
  }
  solver.set_radius_scale(s0);
  solver.setup(p);
  CompactionReport rep;
  rep.dt = solver.dt();
  const auto [max_steps, stall_steps] = compaction_budgets(c, solver.stats(p).n_grains);

  std::int64_t steps = 0;
  const double s = grow(solver, p, c, s0, s_final, max_steps, steps, rep);
  rep.steps_growth = steps;
  solver.set_tangential(relax_tangential);
  solver.set_friction(c.friction);
  solver.set_rolling(dem.contact.rolling);
  solver.set_twisting(dem.contact.twisting);
  const DemStats st = relax(solver, p, c, max_steps, stall_steps, steps, rep);

  // Bake the final scale into the radii.
  const double s_end = rep.jammed ? s : s_final;
  for (std::size_t i = 0; i < p.size(); ++i)
    p.radius[i] *= s_end;
  rep.porosity = 1.0 - s_end * s_end * s_end * v_solid / box.volume();
  rep.radius_scale = s_end;
  rep.target_radius_scale = s_final;
  rep.coordination = st.coordination;
  rep.coordination_no_rattlers = st.coordination_no_rattlers;
  rep.max_overlap = st.max_overlap;
  rep.ke_per_grain = st.kinetic_energy_per_grain();
  rep.time = static_cast<double>(steps) * solver.dt();
  return rep;
}

} // namespace wetpack::dem
