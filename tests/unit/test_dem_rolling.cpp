// Unit tests of the rolling-resistance sub-model (contact_law.hpp, rolling spring):
// the closed form M_r = −k_r θ below the limit, saturation at μ_r R* F_n with the history
// truncated, the sign (the torque resists the relative rolling and does negative work on it),
// the twist left free, names and validation, and the rolling history in migration records;
// the twisting spring (−k_tw ψ, saturating at its limit).
// References: Iwashita & Oda (1998) J. Eng. Mech. 124:285 (elastic-plastic rolling spring);
// Marshall (2009) J. Comput. Phys. 228:1541 (twisting spring on the contact disc).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "wetpack/core/error.hpp"
#include "wetpack/dem/contact_law.hpp"
#include "wetpack/dem/particles.hpp"

using namespace wetpack;
using namespace wetpack::dem;

TEST_CASE("Rolling spring: -k_r theta below the limit, mu_r R* F_n above it",
          "[dem][contact][rolling]") {
  const double k_r = 4.0, mu_r = 0.1, r_star = 0.25, f_n = 2.0;
  const double limit = mu_r * r_star * f_n; // 0.05
  // Below the limit: exactly −k_r θ, history untouched.
  Vec3 theta{0.002, -0.003, 0.0};
  const Vec3 m = rolling_spring(k_r, limit, theta);
  CHECK(m.x == -k_r * 0.002);
  CHECK(m.y == -k_r * -0.003);
  CHECK(m.z == 0.0);
  CHECK(theta.x == 0.002);
  // Drive the relative rolling at a constant rate: the torque grows linearly, saturates at
  // the limit, always opposes the rolling, and the history is truncated to limit / k_r.
  theta = Vec3{};
  const Vec3 spin{0.0, 0.0, 1.0}; // relative rolling spin about z [1/time]
  const double dt = 1e-3;
  double work = 0.0, m_max = 0.0;
  Vec3 mr{};
  for (int k = 0; k < 100; ++k) {
    theta += dt * spin;
    mr = rolling_spring(k_r, limit, theta);
    m_max = std::max(m_max, norm(mr));
    work += dot(mr, spin) * dt; // power of the rolling torque on the relative rotation
    if ((k + 1) * dt * k_r < limit * (1.0 - 1e-12))
      CHECK(mr.z == Approx(-k_r * dt * (k + 1)).epsilon(1e-14));
  }
  CHECK(m_max == Approx(limit).epsilon(1e-14));
  CHECK(norm(mr) == Approx(limit).epsilon(1e-14));
  CHECK(theta.z == Approx(limit / k_r).epsilon(1e-14));
  CHECK(mr.z < 0.0);
  CHECK(work < 0.0); // the rolling torque resists, never drives
  // Elastic part of the work: −½ k_r θ² at the elastic limit; the rest is plastic.
  CHECK(rolling_energy(k_r, theta) == Approx(0.5 * limit * limit / k_r));
  CHECK(-work > rolling_energy(k_r, theta));
  // Zero limit (μ_r = 0): no torque, no history.
  Vec3 t0{0.01, 0.0, 0.0};
  CHECK(norm(rolling_spring(k_r, 0.0, t0)) == 0.0);
  CHECK(norm(t0) == 0.0);
}

TEST_CASE("Twisting spring: -k_tw psi below the limit, saturated and truncated above",
          "[dem][contact][rolling]") {
  const double k_tw = 2.0, limit = 0.01;
  double psi = 0.003;
  CHECK(twisting_spring(k_tw, limit, psi) == -k_tw * 0.003);
  CHECK(psi == 0.003);
  psi = -0.02; // k_tw |ψ| = 0.04 > limit
  CHECK(twisting_spring(k_tw, limit, psi) == Approx(limit));
  CHECK(psi == Approx(-limit / k_tw));
  CHECK(twisting_model_from_name("marshall") == TwistingModel::marshall);
  CHECK(to_string(TwistingModel::none) == "none");
  CHECK_THROWS_AS(twisting_model_from_name("sds"), InputError);
}

TEST_CASE("Rolling spin drops the twist about the normal", "[dem][contact][rolling]") {
  const Vec3 n{0.0, 0.6, 0.8};
  const Vec3 w{0.3, -0.2, 0.5};
  const Vec3 r = rolling_spin(w, n);
  CHECK(dot(r, n) == Approx(0.0).margin(1e-15));
  CHECK(norm(rolling_spin(2.5 * n, n)) == Approx(0.0).margin(1e-15)); // pure twist: free
  const Vec3 t{0.0, 0.8, -0.6};                                       // tangent: kept whole
  CHECK(norm(rolling_spin(t, n) - t) == Approx(0.0).margin(1e-15));
}

TEST_CASE("Rolling sub-model is chosen by name and validated", "[dem][contact][rolling]") {
  CHECK(rolling_model_from_name("none") == RollingModel::none);
  CHECK(rolling_model_from_name("spring") == RollingModel::spring);
  CHECK(to_string(RollingModel::spring) == "spring");
  CHECK(ContactParams{}.rolling == RollingModel::none); // off unless asked for
  CHECK_THROWS_AS(rolling_model_from_name("sds"), InputError);
  ContactParams bad;
  bad.rolling = RollingModel::spring;
  bad.rolling_friction = -0.1;
  CHECK_THROWS_AS(make_contact_model(bad), InputError);
  bad.rolling_friction = 0.1;
  bad.kr_over_kt = 0.0;
  CHECK_THROWS_AS(make_contact_model(bad), InputError);
  bad.kr_over_kt = 1.0;
  CHECK_NOTHROW(make_contact_model(bad));
}

TEST_CASE("A migration record carries the rolling history", "[unit][dem][rolling]") {
  Particles src;
  for (int k = 0; k < 3; ++k)
    src.push_back(10 + k, {1.0 * k, 0.0, 0.0}, {}, {}, 0.5, 1.0);
  src.n_owned = 3;
  src.springs[1] = {{11, {1e-3, 0.0, 0.0}}};
  src.rolls[1] = {{10, {0.0, 2e-3, 0.0}, 0.5e-3}, {12, {0.0, 0.0, -4e-3}, -1e-3}};
  std::vector<char> bytes;
  src.pack_owned(1, bytes);
  src.pack_owned(2, bytes);
  Particles dst;
  dst.unpack_owned(bytes);
  REQUIRE(dst.n_owned == 2);
  REQUIRE(dst.rolls[0].size() == 2);
  CHECK(dst.rolls[0][0].other_id == 10);
  CHECK(dst.rolls[0][0].theta.y == 2e-3);
  CHECK(dst.rolls[0][1].theta.z == -4e-3);
  CHECK(dst.rolls[0][0].twist == 0.5e-3);
  CHECK(dst.rolls[0][1].twist == -1e-3);
  CHECK(dst.springs[0].size() == 1);
  CHECK(dst.rolls[1].empty());
  CHECK(dst.id[1] == 12);
  // Removal and sorting move the rolling history with its grain.
  src.remove_owned(std::vector<char>{1, 0, 0});
  CHECK(src.rolls[0].size() == 2);
  src.id[0] = 99;
  src.sort_owned_by_id();
  CHECK(src.id[1] == 99);
  CHECK(src.rolls[1].size() == 2);
  CHECK(src.rolls[0].empty());
}
