// Verification of the DEM solver on two-sphere collisions against closed forms:
//  - undamped head-on Hertz impact: peak force from energy balance ½ m* v² = (8/15) E* √R*
//    δ_max^{5/2} and contact duration t_c = 2.868 (m*² / (R* E*² v))^{1/5}
//    (Johnson 1985, Contact Mechanics §11.4), both within 2 %;
//  - Tsuji viscous damping: measured restitution equals the requested e at two impact speeds
//    (Tsuji et al. 1992: e depends on α only);
//  - oblique sliding impact: tangential force equals μ F_n while the contact slides.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>

#include "wetpack/dem/dem_solver.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

struct Collision {
  double peak_force = 0.0;
  double duration = 0.0;
  double restitution = 0.0;
  double max_sliding_ratio_error = 0.0; // max | |F_t| / (μ F_n) − 1 | while sliding
  int sliding_steps = 0;
};

/// Two grains of radius r1, r2 (density 1) approaching along x at relative speed v, with a
/// tangential relative speed vt along y. Time step dt_fraction × t_c.
Collision collide(double r1, double r2, double v, double vt, const ContactParams& cp,
                  double dt_fraction) {
  geometry::Box box{{12.0, 12.0, 12.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 2.0);
  Particles p;
  const double m1 = 4.0 / 3.0 * M_PI * r1 * r1 * r1, m2 = 4.0 / 3.0 * M_PI * r2 * r2 * r2;
  const double gap = 1e-3;
  p.push_back(0, {6.0 - r1 - gap, 6.0, 6.0}, {v * m2 / (m1 + m2), vt * m2 / (m1 + m2), 0}, {}, r1,
              m1);
  p.push_back(1, {6.0 + r2, 6.0, 6.0}, {-v * m1 / (m1 + m2), -vt * m1 / (m1 + m2), 0}, {}, r2, m2);
  p.n_owned = 2;
  const ContactModel model = make_contact_model(cp);
  const double e_star = model.pair_modulus, r_star = reduced_radius(r1, r2),
               m_star = reduced_mass(m1, m2);
  DemParams dp;
  dp.contact = cp;
  dp.dt = dt_fraction * hertz_collision_time(e_star, r_star, m_star, v);
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  Collision c;
  bool in_contact = false, done = false;
  double t = 0.0, t_start = 0.0, prev_delta = -gap;
  for (int step = 0; step < 2000000 && !done; ++step) {
    solver.step(p);
    t += solver.dt();
    // Grain order may change on migration: find them by id.
    const std::size_t a = p.id[0] == 0 ? 0 : 1, b = 1 - a;
    const Vec3 d = p.x[b] - p.x[a];
    const double delta = r1 + r2 - norm(d);
    if (!in_contact && delta > 0.0) {
      in_contact = true;
      t_start = t - solver.dt() * delta / (delta - prev_delta); // interpolated onset
    }
    if (in_contact) {
      const Vec3 n = (1.0 / norm(d)) * d;
      const Vec3 f = p.force[a];
      const double f_normal = -dot(f, n);
      c.peak_force = std::max(c.peak_force, f_normal);
      const Vec3 ft = f + f_normal * n;
      if (cp.tangential == TangentialModel::spring && delta > 0.0 && step % 2 == 0) {
        const double fe = hertz_normal(e_star, r_star, delta).force;
        const double ratio = norm(ft) / (cp.friction * fe);
        if (ratio > 0.999) {
          ++c.sliding_steps;
          c.max_sliding_ratio_error = std::max(c.max_sliding_ratio_error, std::abs(ratio - 1.0));
        }
      }
      if (delta <= 0.0) {
        c.duration = t - solver.dt() * (-delta) / (prev_delta - delta) - t_start;
        done = true;
      }
    }
    prev_delta = delta;
  }
  const std::size_t a = p.id[0] == 0 ? 0 : 1, b = 1 - a;
  c.restitution = (p.v[b].x - p.v[a].x) / v;
  return c;
}

} // namespace

TEST_CASE("Undamped Hertz collision: peak force and duration match the closed form",
          "[dem][verification]") {
  ContactParams cp;
  cp.tangential = TangentialModel::none;
  cp.damping = DampingModel::none;
  for (double v : {0.05, 1.0}) {
    for (double r2 : {0.5, 0.3}) {
      const double r1 = 0.5;
      const double m1 = 4.0 / 3.0 * M_PI * r1 * r1 * r1, m2 = 4.0 / 3.0 * M_PI * r2 * r2 * r2;
      const double e_star = 500.0, r_star = reduced_radius(r1, r2), m_star = reduced_mass(m1, m2);
      const double delta_max = hertz_max_overlap(e_star, r_star, m_star, v);
      const double f_max = hertz_normal(e_star, r_star, delta_max).force;
      const double t_c = hertz_collision_time(e_star, r_star, m_star, v);
      const Collision c = collide(r1, r2, v, 0.0, cp, 1e-3);
      INFO("v = " << v << ", r2 = " << r2);
      CHECK(c.peak_force == Approx(f_max).epsilon(0.02));
      CHECK(c.duration == Approx(t_c).epsilon(0.02));
      CHECK(c.restitution == Approx(1.0).epsilon(1e-4)); // elastic
    }
  }
}

TEST_CASE("Tsuji-damped collision: restitution is the requested one at any impact speed",
          "[dem][verification]") {
  ContactParams cp;
  cp.tangential = TangentialModel::none;
  cp.damping = DampingModel::viscous;
  for (double e : {0.3, 0.7}) {
    cp.restitution = e;
    for (double v : {0.02, 1.0}) {
      INFO("e = " << e << ", v = " << v);
      CHECK(collide(0.5, 0.4, v, 0.0, cp, 5e-4).restitution == Approx(e).epsilon(0.005));
    }
  }
}

TEST_CASE("Oblique sliding impact: tangential force saturates at mu F_n", "[dem][verification]") {
  ContactParams cp;
  cp.tangential = TangentialModel::spring;
  cp.damping = DampingModel::none;
  cp.friction = 0.5;
  const Collision c = collide(0.5, 0.5, 0.1, 0.5, cp, 1e-3);
  CHECK(c.sliding_steps > 200);
  CHECK(c.max_sliding_ratio_error < 1e-9);
}
