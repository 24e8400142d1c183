// Unit tests of the capdem flux limiters (flux_limits.hpp): the link cap bounds |Q| and is
// odd; the switches take their end values outside their bands and are C¹ at the band edges;
// an interior face's limited flux is antisymmetric bit for bit (so internal transfer
// conserves water exactly) and stops at a full receiver; every derivative against centred
// finite differences, including states inside the blend band of the receiver weight.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "wetpack/transport/flux_limits.hpp"

using namespace wetpack::transport;

namespace {
FluxLimits limits() {
  FluxLimits L;
  L.on = true;
  return L;
}
} // namespace

TEST_CASE("flux limits: link cap is odd, bounded by q_c and close to identity for small fluxes") {
  const double qc = 0.05;
  for (double q : {1e-6, 1e-3, 0.01, 0.05, 0.2, 10.0}) {
    CHECK(link_cap(-q, qc).v == -link_cap(q, qc).v);
    CHECK(std::abs(link_cap(q, qc).v) < qc);
    CHECK(link_cap(q, qc).v <= q);
  }
  CHECK(link_cap(0.005, qc).v == Approx(0.005).epsilon(1e-4)); // 10 % of the cap: 2.5e-5 off
  CHECK(link_cap(100.0, qc).v == Approx(qc).epsilon(1e-9));
  const double h = 1e-7;
  for (double q : {-0.3, -0.04, 0.0, 0.01, 0.06})
    CHECK(link_cap(q, qc).d ==
          Approx((link_cap(q + h, qc).v - link_cap(q - h, qc).v) / (2 * h)).epsilon(1e-6));
}

TEST_CASE("flux limits: switches take their end values and are C1 at the band edges") {
  CHECK(fill_switch(0.5, 0.99, 0.995).v == 1.0);
  CHECK(fill_switch(0.995, 0.99, 0.995).v == 0.0);
  CHECK(fill_switch(0.9925, 0.99, 0.995).v == Approx(0.5));
  CHECK(floor_switch(0.005, 0.01, 0.005).v == 0.0);
  CHECK(floor_switch(0.02, 0.01, 0.005).v == 1.0);
  const double e = 1e-9;
  // Value and slope continuous at both edges (slope → 0 from inside).
  for (double S : {0.99, 0.995}) {
    CHECK(fill_switch(S - e, 0.99, 0.995).v ==
          Approx(fill_switch(S + e, 0.99, 0.995).v).margin(1e-6));
    CHECK(std::abs(fill_switch(S + (S < 0.992 ? e : -e), 0.99, 0.995).d) < 1e-3);
  }
  const double h = 1e-8;
  for (double S : {0.991, 0.993, 0.9945})
    CHECK(fill_switch(S, 0.99, 0.995).d ==
          Approx((fill_switch(S + h, 0.99, 0.995).v - fill_switch(S - h, 0.99, 0.995).v) / (2 * h))
              .epsilon(1e-6));
  for (double V : {0.011, 0.0125, 0.0149})
    CHECK(
        floor_switch(V, 0.01, 0.005).d ==
        Approx((floor_switch(V + h, 0.01, 0.005).v - floor_switch(V - h, 0.01, 0.005).v) / (2 * h))
            .epsilon(1e-6));
}

TEST_CASE("flux limits: interior faces are antisymmetric bit for bit and stop at a full receiver") {
  const FluxLimits L = limits();
  const double Vv_i = 0.31, Vv_j = 0.27;
  for (double q : {-0.2, -1e-3, -3e-5, 0.0, 2e-5, 4e-4, 0.07})
    for (double Si : {0.5, 0.992, 0.999})
      for (double Sj : {0.3, 0.9935, 0.996}) {
        const LimitedFlux ij = limit_interior(L, q, Si * Vv_i, Vv_i, Sj * Vv_j, Vv_j);
        const LimitedFlux ji = limit_interior(L, -q, Sj * Vv_j, Vv_j, Si * Vv_i, Vv_i);
        CHECK(ij.Q == -ji.Q);
        if (std::abs(q) > 100 * L.blend) { // receiver full → nothing flows into it
          const double S_recv = q > 0 ? Si : Sj;
          if (S_recv >= L.fill_end)
            CHECK(std::abs(ij.Q) < 1e-12);
          if (S_recv <= L.fill_begin)
            CHECK(std::abs(ij.Q) == Approx(std::abs(link_cap(q, L.link_cap).v)).epsilon(1e-12));
        }
      }
}

TEST_CASE("flux limits: derivatives of limited fluxes match centred finite differences") {
  const FluxLimits L = limits();
  const double Vv_i = 0.31, Vv_j = 0.27, h = 1e-9, hq = 1e-10;
  for (double q : {-0.08, -5e-5, 3e-5, 2e-4, 0.04})
    for (double Si : {0.6, 0.9915, 0.9938})
      for (double Sj : {0.4, 0.992, 0.9941}) {
        const double Vi = Si * Vv_i, Vj = Sj * Vv_j;
        auto Q = [&](double qq, double a, double b) {
          return limit_interior(L, qq, a, Vv_i, b, Vv_j).Q;
        };
        const LimitedFlux l = limit_interior(L, q, Vi, Vv_i, Vj, Vv_j);
        CHECK(
            l.dQ_dq ==
            Approx((Q(q + hq, Vi, Vj) - Q(q - hq, Vi, Vj)) / (2 * hq)).epsilon(1e-5).margin(1e-9));
        CHECK(l.dQ_dV_i ==
              Approx((Q(q, Vi + h, Vj) - Q(q, Vi - h, Vj)) / (2 * h)).epsilon(1e-5).margin(1e-9));
        CHECK(l.dQ_dV_j ==
              Approx((Q(q, Vi, Vj + h) - Q(q, Vi, Vj - h)) / (2 * h)).epsilon(1e-5).margin(1e-9));
      }
  for (bool inflow : {true, false})
    for (double V : {0.0105, 0.0123, 0.2, 0.99 * Vv_i + 0.002}) {
      const double q = inflow ? 0.03 : -0.03;
      auto Q = [&](double qq, double v) { return limit_boundary(L, qq, inflow, v, Vv_i).Q; };
      const LimitedFlux l = limit_boundary(L, q, inflow, V, Vv_i);
      CHECK(l.dQ_dq == Approx((Q(q + hq, V) - Q(q - hq, V)) / (2 * hq)).epsilon(1e-5).margin(1e-9));
      CHECK(l.dQ_dV_i == Approx((Q(q, V + h) - Q(q, V - h)) / (2 * h)).epsilon(1e-5).margin(1e-9));
    }
}

namespace {
// The blended interior flux as limit_interior computed it before its shortcut for flat switches
// (kept here as the reference the shortcut must reproduce bit for bit).
LimitedFlux blended_interior(const FluxLimits& L, double q, double V_i, double Vvoid_i, double V_j,
                             double Vvoid_j) {
  const Limited c = link_cap(q, L.link_cap);
  const Limited fi = fill_switch(V_i / Vvoid_i, L.fill_begin, L.fill_end);
  const Limited fj = fill_switch(V_j / Vvoid_j, L.fill_begin, L.fill_end);
  const Limited a = receiver_weight(c.v, L.blend);
  const bool into_i = c.v >= 0.0;
  const double m = into_i ? a.v * fi.v + (1.0 - a.v) * fj.v : a.v * fj.v + (1.0 - a.v) * fi.v;
  const double w_i = into_i ? a.v : 1.0 - a.v;
  const double dg_dc = m + c.v * a.d * (fi.v - fj.v);
  return {c.v * m, dg_dc * c.d, c.v * w_i * fi.d / Vvoid_i, c.v * (1.0 - w_i) * fj.d / Vvoid_j};
}

bool same_bits(double a, double b) {
  return std::signbit(a) == std::signbit(b) && (a == b || (std::isnan(a) && std::isnan(b)));
}
} // namespace

TEST_CASE("flux limits: the flat-switch shortcut is the blended flux bit for bit, signed zeros "
          "included") {
  const FluxLimits L = limits();
  const double Vv_i = 0.31, Vv_j = 0.27;
  // Fluxes across the blend band (|q| ~ ε), beyond tanh's saturation and across the link cap;
  // cells both below S_0 (switches 1), both above S_1 (switches 0), and mixed (no shortcut).
  std::vector<double> qs = {0.0, -0.0, 1e-300, -1e-300};
  for (double x = 1e-9; x < 1.0; x *= 1.37) {
    qs.push_back(x);
    qs.push_back(-x);
  }
  int flat = 0, compared = 0;
  for (double q : qs)
    for (double Si : {0.0, 0.2, 0.7, 0.99, 0.992, 0.995, 0.999})
      for (double Sj : {0.0, 0.4, 0.98999, 0.99, 0.9999, 1.0}) {
        const LimitedFlux got = limit_interior(L, q, Si * Vv_i, Vv_i, Sj * Vv_j, Vv_j);
        const LimitedFlux ref = blended_interior(L, q, Si * Vv_i, Vv_i, Sj * Vv_j, Vv_j);
        const bool ok = same_bits(got.Q, ref.Q) && same_bits(got.dQ_dq, ref.dQ_dq) &&
                        same_bits(got.dQ_dV_i, ref.dQ_dV_i) && same_bits(got.dQ_dV_j, ref.dQ_dV_j);
        if (!ok)
          FAIL("q " << q << " S_i " << Si << " S_j " << Sj);
        ++compared;
        flat += (Si <= 0.99 && Sj <= 0.99) || (Si >= 0.995 && Sj >= 0.995);
      }
  CHECK(compared > 1000);
  CHECK(flat > compared / 3); // the shortcut was taken on a good part of them
}

namespace {
using T = LiteralTransfer;
double total(const std::vector<double>& V) {
  double s = 0.0;
  for (double v : V)
    s += v;
  return s;
}
} // namespace

TEST_CASE("literal pass: each of the authors' limits, in the order of the transfers") {
  FluxLimits L; // link cap 0.05, floor 0.01, fill end 0.995
  const double dt = 0.1;
  const std::vector<double> Vv = {1.0, 1.0, 1.0};
  SECTION("an unlimited transfer moves q dt, and interior transfers conserve water exactly") {
    std::vector<double> V = {0.5, 0.4, 0.3};
    const std::vector<T> t = {{0, 1, 0.02}, {1, 2, -0.03}, {2, 0, 0.01}};
    const double before = total(V);
    const LiteralOutcome o = literal_pass(V, Vv, t, dt, L);
    CHECK(V[0] == Approx(0.5 + 0.002 - 0.001).epsilon(1e-15));
    CHECK(V[1] == Approx(0.4 - 0.002 - 0.003).epsilon(1e-15));
    CHECK(V[2] == Approx(0.3 + 0.003 + 0.001).epsilon(1e-15));
    CHECK(total(V) == Approx(before).epsilon(1e-15));
    CHECK(o.boundary == 0.0);
    CHECK(o.destroyed == 0.0);
  }
  SECTION("the link cap: |d| <= 0.05 dt whatever q") {
    std::vector<double> V = {0.5, 0.5, 0.5};
    literal_pass(V, Vv, std::vector<T>{{0, 1, 7.0}, {2, 1, -7.0}}, dt, L);
    CHECK(V[0] == Approx(0.505));
    CHECK(V[1] == Approx(0.5 - 0.005 + 0.005));
    CHECK(V[2] == Approx(0.495));
  }
  SECTION("the giver keeps the floor (an absolute 0.01 of water), on either side of the pair") {
    std::vector<double> V = {0.5, 0.012, 0.5};
    literal_pass(V, Vv, std::vector<T>{{0, 1, 0.04}}, dt, L); // j gives
    CHECK(V[1] == Approx(0.01).epsilon(1e-14));
    CHECK(V[0] == Approx(0.502).epsilon(1e-14));
    std::vector<double> W = {0.013, 0.5, 0.5};
    literal_pass(W, Vv, std::vector<T>{{0, 1, -0.04}}, dt, L); // i gives
    CHECK(W[0] == Approx(0.01).epsilon(1e-14));
    CHECK(W[1] == Approx(0.503).epsilon(1e-14));
  }
  SECTION("the receiver fills to 0.995 of its void; one above it gives back down to it") {
    std::vector<double> V = {0.994, 0.5, 0.5};
    literal_pass(V, Vv, std::vector<T>{{0, 1, 0.04}}, dt, L);
    CHECK(V[0] == Approx(0.995).epsilon(1e-15));
    CHECK(V[1] == Approx(0.499).epsilon(1e-15));
    std::vector<double> W = {0.998, 0.5, 0.5}; // above the cap (the grains moved): d < 0
    literal_pass(W, Vv, std::vector<T>{{0, 1, 0.001}}, dt, L);
    CHECK(W[0] == Approx(0.995).epsilon(1e-15));
    CHECK(W[1] == Approx(0.503).epsilon(1e-15));
  }
  SECTION("later transfers see what earlier ones left (the order matters)") {
    std::vector<double> A = {0.9945, 0.5, 0.5}, B = A;
    const std::vector<T> one = {{0, 1, 0.004}, {0, 2, 0.004}};
    const std::vector<T> other = {{0, 2, 0.004}, {0, 1, 0.004}};
    literal_pass(A, Vv, one, dt, L);
    literal_pass(B, Vv, other, dt, L);
    CHECK(A[0] == Approx(0.995));
    CHECK(B[0] == Approx(0.995));
    // The first giver's 0.0004 fits (0.9949); the second's would pass 0.995: it gives 0.0001.
    CHECK(A[1] == Approx(0.4996).epsilon(1e-14));
    CHECK(A[2] == Approx(0.4999).epsilon(1e-14));
    CHECK(B[2] == Approx(0.4996).epsilon(1e-14));
    CHECK(B[1] == Approx(0.4999).epsilon(1e-14));
  }
  SECTION("boundary inflow is capped, then cut back to 0.995 with the excess destroyed") {
    std::vector<double> V = {0.993, 0.5, 0.5};
    const LiteralOutcome o = literal_pass(V, Vv, std::vector<T>{{0, T::kBoundary, 0.04}}, dt, L);
    CHECK(o.boundary == Approx(0.004));
    CHECK(o.destroyed == Approx(0.002));
    CHECK(V[0] == Approx(0.995).epsilon(1e-15));
    std::vector<double> W = {0.5, 0.5, 0.5};
    const LiteralOutcome p = literal_pass(W, Vv, std::vector<T>{{1, T::kBoundary, 3.0}}, dt, L);
    CHECK(p.boundary == Approx(0.005)); // the link cap
    CHECK(p.destroyed == 0.0);
    CHECK(W[1] == Approx(0.505));
  }
  SECTION("boundary outflow is floored at 0.01: water is created, counted as destroyed < 0") {
    std::vector<double> V = {0.5, 0.012, 0.5};
    const LiteralOutcome o = literal_pass(V, Vv, std::vector<T>{{1, T::kBoundary, -0.04}}, dt, L);
    CHECK(o.boundary == Approx(-0.004));
    CHECK(o.destroyed == Approx(-0.002));
    CHECK(V[1] == Approx(0.01).epsilon(1e-15));
    // The sample gains boundary − destroyed, exactly what its water changed by.
    CHECK(total(V) - 1.012 == Approx(o.boundary - o.destroyed).margin(1e-15));
  }
}
