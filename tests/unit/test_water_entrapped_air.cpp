// Unit tests of the entrapped-air pressure, paper eq. (4) (MODEL.md §3).
#include <catch2/catch.hpp>

#include <cmath>

#include "wetpack/water/entrapped_air.hpp"

using namespace wetpack::water;

TEST_CASE("water: Entrapped air pressure: values of eq. (4)", "[water][unit]") {
  const double S_rc = 0.98, u_a = 0.01;
  CHECK(entrapped_air_pressure(0.5, S_rc, u_a).du == 0.0);
  CHECK(entrapped_air_pressure(0.98, S_rc, u_a).du == 0.0);
  CHECK(entrapped_air_pressure(0.98, S_rc, u_a).ddu_dS == 0.0);
  // S = 0.99: (0.99 − 0.98)/(1 − 0.99) = 1 → Δu = u_a.
  CHECK(entrapped_air_pressure(0.99, S_rc, u_a).du == Approx(0.01).epsilon(1e-12));
  // S = 0.995: 0.015/0.005 = 3.
  CHECK(entrapped_air_pressure(0.995, S_rc, u_a).du == Approx(0.03).epsilon(1e-12));
  // Continuous at S_rc.
  CHECK(entrapped_air_pressure(0.98 + 1e-12, S_rc, u_a).du == Approx(0.0).margin(1e-11));
}

TEST_CASE("water: Entrapped air pressure: derivative matches finite differences", "[water][unit]") {
  const double S_rc = 0.95, u_a = 0.01;
  for (double S : {0.951, 0.96, 0.98, 0.995, 0.9995}) {
    const double h = 1e-6 * (1.0 - S);
    const double fd = (entrapped_air_pressure(S + h, S_rc, u_a).du -
                       entrapped_air_pressure(S - h, S_rc, u_a).du) /
                      (2.0 * h);
    CHECK(entrapped_air_pressure(S, S_rc, u_a).ddu_dS == Approx(fd).epsilon(1e-6));
  }
}

TEST_CASE("water: Entrapped air pressure: S >= 1 returns +infinity", "[water][unit]") {
  const AirPressure at_one = entrapped_air_pressure(1.0, 0.98, 0.01);
  CHECK(std::isinf(at_one.du));
  CHECK(at_one.du > 0.0);
  CHECK(std::isinf(entrapped_air_pressure(1.2, 0.98, 0.01).ddu_dS));
  // Grows without bound as S → 1.
  CHECK(entrapped_air_pressure(1.0 - 1e-9, 0.98, 0.01).du > 1e5);
}
