// Unit tests of the implicit solve's air unknown (primary_variable.hpp): the identity below
// S_rc bit for bit, a round trip to rounding above it, value and slope continuous at S_rc,
// the slope against centred finite differences, every finite unknown below S = 1, and the
// entrapped-air pressure of eq. 4 linear in the unknown (what makes Newton's model exact there).
#include <catch2/catch.hpp>

#include <cmath>

#include "wetpack/transport/primary_variable.hpp"
#include "wetpack/water/entrapped_air.hpp"

using namespace wetpack::transport;

TEST_CASE("air unknown: identity below S_rc, round trip above, continuous value and slope",
          "[transport][unit]") {
  const PrimaryMap m{0.98};
  const double Vv = 0.37;
  for (double s : {1e-6, 0.1, 0.5, 0.9, 0.98}) {
    const double V = s * Vv;
    CHECK(m.to_unknown(V, Vv) == V); // bit for bit
    CHECK(m.to_water(V, Vv) == V);
    CHECK(m.slope(V, Vv) == 1.0);
  }
  for (double s : {0.9800001, 0.981, 0.99, 0.995, 0.9999, 1.0 - 1e-9}) {
    const double V = s * Vv, y = m.to_unknown(V, Vv);
    CHECK(y >= V);
    CHECK(m.to_water(y, Vv) == Approx(V).epsilon(1e-13));
  }
  // Continuous value and slope at y = S_rc V_void (the slope is 1 on both sides).
  const double y0 = 0.98 * Vv, e = 1e-9 * Vv;
  CHECK(m.to_water(y0 + e, Vv) == Approx(y0 + e).epsilon(1e-15));
  CHECK(m.slope(y0 + e, Vv) == Approx(1.0).epsilon(1e-7));
}

TEST_CASE("air unknown: slope against finite differences, monotone, below S = 1 everywhere",
          "[transport][unit]") {
  const PrimaryMap m{0.95};
  const double Vv = 0.8;
  double last = -1.0;
  for (double y : {0.1, 0.5, 0.7601, 0.77, 0.8, 1.0, 3.0, 40.0}) { // not at the kink 0.76
    const double h = 1e-6 * y;
    const double fd = (m.to_water(y + h, Vv) - m.to_water(y - h, Vv)) / (2.0 * h);
    CHECK(m.slope(y, Vv) == Approx(fd).epsilon(1e-6));
    const double V = m.to_water(y, Vv);
    CHECK(V > last);
    CHECK(V < Vv);
    last = V;
  }
  CHECK(m.to_water(1e12, Vv) < Vv);
}

TEST_CASE("air unknown: the entrapped-air pressure is linear in the unknown", "[transport][unit]") {
  const double s_rc = 0.98, u_a = 0.01, Vv = 0.5;
  const PrimaryMap m{s_rc};
  for (double y : {0.491, 0.495, 0.5, 0.6, 2.0}) {
    const double S = m.to_water(y, Vv) / Vv;
    const double expected = u_a * (y / Vv - s_rc) / (1.0 - s_rc);
    CHECK(wetpack::water::entrapped_air_pressure(S, s_rc, u_a).du ==
          Approx(expected).epsilon(1e-9));
  }
}
