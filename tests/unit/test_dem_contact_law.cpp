// Unit tests of the contact sub-models (contact_law.hpp): Hertz force/stiffness/energy
// consistency, Tsuji restitution e(α), spring rotation and Coulomb truncation, names.
#include <catch2/catch.hpp>

#include <cmath>

#include "wetpack/core/error.hpp"
#include "wetpack/dem/contact_law.hpp"

using namespace wetpack;
using namespace wetpack::dem;

TEST_CASE("Hertz force is the derivative of the Hertz energy, stiffness of the force",
          "[dem][contact]") {
  const double e = pair_modulus(1000.0, 1000.0), r = reduced_radius(0.5, 0.45);
  CHECK(e == Approx(500.0));
  CHECK(r == Approx(0.5 * 0.45 / 0.95));
  for (double delta : {1e-5, 1e-3, 2e-2}) {
    const double h = 1e-6 * delta;
    const double dU = (hertz_energy(e, r, delta + h) - hertz_energy(e, r, delta - h)) / (2 * h);
    const HertzForce f = hertz_normal(e, r, delta);
    CHECK(f.force == Approx(dU).epsilon(1e-7));
    CHECK(f.force == Approx(4.0 / 3.0 * e * std::sqrt(r) * std::pow(delta, 1.5)));
    const double dF =
        (hertz_normal(e, r, delta + h).force - hertz_normal(e, r, delta - h).force) / (2 * h);
    CHECK(f.stiffness == Approx(dF).epsilon(1e-7));
  }
}

// Dimensional damped Hertz collision m* δ'' = −k δ^{3/2} − α √(m* k) δ^{1/4} δ', by RK4,
// independent of the library's dimensionless integrator.
static double restitution_dimensional(double alpha, double m, double k, double v0) {
  auto acc = [&](double d, double w) {
    const double dp = std::max(d, 0.0);
    return (-k * std::pow(dp, 1.5) - alpha * std::sqrt(m * k) * std::pow(dp, 0.25) * w) / m;
  };
  const double tc = 3.3 * std::pow(m * m / (k * k * v0), 0.2);
  const double h = tc * 2e-6;
  double d = 0, w = v0;
  while (true) {
    const double k1d = w, k1w = acc(d, w);
    const double k2d = w + 0.5 * h * k1w, k2w = acc(d + 0.5 * h * k1d, k2d);
    const double k3d = w + 0.5 * h * k2w, k3w = acc(d + 0.5 * h * k2d, k3d);
    const double k4d = w + h * k3w, k4w = acc(d + h * k3d, k4d);
    const double dn = d + h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double wn = w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
    if (dn <= 0.0 && d > 0.0)
      return -(w + d / (d - dn) * (wn - w)) / v0;
    d = dn;
    w = wn;
  }
}

TEST_CASE("Tsuji damping: e depends on alpha only and tsuji_alpha inverts it",
          "[dem][contact][verification]") {
  // Reference: Tsuji, Tanaka & Ishida (1992) Powder Technol. 71:239, eq. 14 and Fig. 3.
  for (double e : {0.2, 0.5, 0.8, 0.95}) {
    const double alpha = tsuji_alpha(e);
    CHECK(tsuji_restitution(alpha) == Approx(e).epsilon(1e-6));
    // Velocity independence, checked on the dimensional ODE at two impact speeds.
    const double k = 4.0 / 3.0 * 500.0 * std::sqrt(0.25);
    CHECK(restitution_dimensional(alpha, 0.26, k, 0.01) == Approx(e).epsilon(2e-4));
    CHECK(restitution_dimensional(alpha, 0.26, k, 1.0) == Approx(e).epsilon(2e-4));
    // Tsuji's own polynomial fit (converted to the m* convention) agrees to 1 % for e ≤ 0.9,
    // 3 % near e = 1.
    CHECK(tsuji_alpha_fit(e) == Approx(alpha).epsilon(e <= 0.9 ? 0.01 : 0.03));
  }
  CHECK(tsuji_restitution(0.0) == 1.0);
  CHECK(tsuji_alpha(1.0) == 0.0);
  CHECK_THROWS_AS(tsuji_alpha(0.0), InputError);
}

TEST_CASE("Spring rotation keeps the length and removes the normal part", "[dem][contact]") {
  const Vec3 n{0.0, 0.6, 0.8};
  const Vec3 xi{0.3, -0.2, 0.5};
  const Vec3 r = rotate_spring(xi, n);
  CHECK(dot(r, n) == Approx(0.0).margin(1e-15));
  CHECK(norm(r) == Approx(norm(xi)).epsilon(1e-14));
  CHECK(norm(rotate_spring(Vec3{}, n)) == 0.0);
}

TEST_CASE("Tangential spring: elastic below the cone, truncated to mu F_n when sliding",
          "[dem][contact]") {
  const double k_t = 10.0, mu = 0.5, f_n = 2.0;
  Vec3 xi{0.01, 0.0, 0.0};
  Vec3 f = tangential_spring(k_t, mu, f_n, xi);
  CHECK(f.x == Approx(-0.1));
  CHECK(xi.x == 0.01);
  // Drive the spring at constant slip: the force grows linearly, then saturates at μ F_n.
  xi = Vec3{};
  double f_max = 0.0;
  for (int k = 0; k < 1000; ++k) {
    xi += Vec3{0.0, 1e-3, 0.0};
    f = tangential_spring(k_t, mu, f_n, xi);
    f_max = std::max(f_max, norm(f));
    if (k < 99)
      CHECK(norm(f) == Approx(k_t * 1e-3 * (k + 1)));
  }
  CHECK(f_max == Approx(mu * f_n).epsilon(1e-14));
  CHECK(norm(f) == Approx(mu * f_n).epsilon(1e-14));
  CHECK(norm(xi) == Approx(mu * f_n / k_t).epsilon(1e-14)); // truncated history
  CHECK(f.y < 0.0);                                         // opposes the slip
}

TEST_CASE("Contact sub-models are chosen by name", "[dem][contact]") {
  CHECK(normal_model_from_name("hertz") == NormalModel::hertz);
  CHECK(tangential_model_from_name("none") == TangentialModel::none);
  CHECK(tangential_model_from_name("spring") == TangentialModel::spring);
  CHECK(damping_model_from_name("viscous") == DampingModel::viscous);
  CHECK(to_string(damping_model_from_name("none")) == "none");
  CHECK_THROWS_AS(normal_model_from_name("hooke"), InputError);
  CHECK_THROWS_AS(tangential_model_from_name("Spring"), InputError);
  ContactParams bad;
  bad.restitution = 1.5;
  CHECK_THROWS_AS(make_contact_model(bad), InputError);
  const ContactModel m = make_contact_model(ContactParams{});
  CHECK(m.pair_modulus == Approx(500.0));
  CHECK(tsuji_restitution(m.alpha) == Approx(0.5).epsilon(1e-6));
}

TEST_CASE("Time scales: Rayleigh time and Hertz collision time", "[dem][contact]") {
  // t_R = π R √(ρ/G) / (0.1631 ν + 0.8766), G = E'(1−ν)/2 = 350 for E' = 1000, ν = 0.3.
  const double t_r = rayleigh_time(0.5, 1.0, 1000.0, 0.3);
  CHECK(t_r == Approx(M_PI * 0.5 * std::sqrt(1.0 / 350.0) / (0.1631 * 0.3 + 0.8766)));
  ContactParams cp;
  const double m = 4.0 / 3.0 * M_PI * 0.125;
  CHECK(critical_time_step(cp, 0.5, m, 0.2) == Approx(0.2 * t_r));
  CHECK_THROWS_AS(critical_time_step(cp, 0.5, m, 0.0), InputError);
  // Collision time scales as v^{-1/5}.
  const double t1 = hertz_collision_time(500, 0.25, 0.26, 1.0);
  CHECK(hertz_collision_time(500, 0.25, 0.26, 32.0) == Approx(t1 / 2.0));
}
