// The limiters of the authors' explicit code (CapDEM, MODEL.md §4), recast as smooth flux
// limiters so that a Newton solver can use them. They belong to the `capdem` scene only: the
// other scenes run the unlimited model of MODEL.md §4.
//
// The authors' code, per explicit step of length dt:
//   (a) caps every link's transfer at 0.05 dt,
//   (b) stops a boundary cell receiving water at 0.995 of its void volume, and stops it giving
//       water at an absolute floor of 0.01,
//   (c) clamps every cell's S at 0.995 after the step (this destroys water).
// Here, with q the unlimited flux into cell i:
//   (a) link cap      c(q) = q / (1 + (q/q_c)^4)^(1/4)              (odd, so Q_ji = −Q_ij)
//   (b) fill switch   f(S) = 1 for S ≤ S_0, 0 for S ≥ S_1, C¹ smoothstep in between
//       floor switch  h(V) = 0 for V ≤ V_f, 1 for V ≥ V_f + band, C¹ smoothstep in between
//   (c) the clamp becomes an inflow limiter on every interior face: the flux is scaled by the
//       fill switch of the cell that receives it,
//         g(q) = q [w(q) f(S_i) + (1 − w(q)) f(S_j)],  w(q) = (1 + tanh(q/ε))/2,
//       which is antisymmetric (g_ji(−q) = −g_ij(q)), so internal transfer stays exactly
//       conservative, and is C¹ across q = 0.
// Pure functions: no PETSc, MPI or I/O.
//
// Taken literally instead (`literal`, the explicit scheme on one rank only): CapDEM's
// liquid_transfer() pass, pair by pair in a fixed order, each transfer changing both cells'
// water at once before the next is limited (literal_pass below). Its boundary clamp destroys
// water; nothing here is smooth.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>

namespace wetpack::transport {

/// Settings of the limiters (all off unless `on`).
struct FluxLimits {
  bool on = false;
  double link_cap = 0.05;    ///< q_c: |Q| of one face saturates at this [volume/time]
  double fill_begin = 0.99;  ///< S_0: inflow into a cell starts to be switched off here …
  double fill_end = 0.995;   ///< S_1: … and is off from here [-]
  double floor = 0.01;       ///< V_f: boundary outflow stops at this cell water [volume]
  double floor_band = 0.005; ///< the outflow switch opens over this much water above V_f [volume]
  double blend = 1e-5;       ///< ε of the receiver blend w(q) [volume/time]
  /// The authors' pass taken literally (literal_pass; `on` is then false: the pass acts on
  /// the unlimited fluxes) with link_cap, floor and fill_end as its hard limits.
  bool literal = false;
};

/// A value and its derivative in its argument.
struct Limited {
  double v = 0.0, d = 0.0;
};

/// Link cap c(q) and dc/dq.
inline Limited link_cap(double q, double q_c) {
  const double r = q / q_c, r4 = r * r * r * r;
  const double base = 1.0 + r4;
  const double den = std::pow(base, 0.25);
  // c = q base^(-1/4);  dc/dq = base^(-1/4) − q (1/4) base^(-5/4) 4 r³/q_c = base^(-5/4).
  return {q / den, 1.0 / (den * base)};
}

/// C¹ smoothstep s(t) = 3t² − 2t³ on [0, 1] (0 below, 1 above) and ds/dt.
inline Limited smoothstep(double t) {
  if (t <= 0.0)
    return {0.0, 0.0};
  if (t >= 1.0)
    return {1.0, 0.0};
  return {t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)};
}

/// Fill switch f(S) and df/dS: 1 below S_0, 0 above S_1.
inline Limited fill_switch(double S, double S0, double S1) {
  const Limited s = smoothstep((S - S0) / (S1 - S0));
  return {1.0 - s.v, -s.d / (S1 - S0)};
}

/// Floor switch h(V) and dh/dV: 0 below V_f, 1 above V_f + band.
inline Limited floor_switch(double V, double V_floor, double band) {
  const Limited s = smoothstep((V - V_floor) / band);
  return {s.v, s.d / band};
}

/// Receiver weight a(|q|) = (1 + tanh(|q|/ε))/2 and da/d|q|: the blend weight of the fill
/// switch of the cell that receives the flux (the giver's is 1 − a). In terms of q, the
/// weight of cell i's switch is w(q) = (1 + tanh(q/ε))/2 (= a for q ≥ 0, 1 − a below), and
/// dw/dq = da/d|q|. Evaluated through |q| so that the two sides of a face, which see q and
/// −q, compute bit-identical blends.
inline Limited receiver_weight(double q, double eps) {
  const double t = std::tanh(std::abs(q) / eps);
  return {0.5 * (1.0 + t), 0.5 * (1.0 - t * t) / eps};
}

/// A limited face flux into cell i and its derivatives: in the unlimited flux q (multiply by
/// ∂q/∂ψ_i, ∂q/∂ψ_j, ∂q/∂A) and directly in the cell waters V_i, V_j.
struct LimitedFlux {
  double Q = 0.0, dQ_dq = 1.0, dQ_dV_i = 0.0, dQ_dV_j = 0.0;
};

/// Interior face: link cap, then the inflow limiter of the receiving cell (S = V/V_void).
inline LimitedFlux limit_interior(const FluxLimits& L, double q, double V_i, double Vvoid_i,
                                  double V_j, double Vvoid_j) {
  const Limited c = link_cap(q, L.link_cap);
  const Limited fi = fill_switch(V_i / Vvoid_i, L.fill_begin, L.fill_end);
  const Limited fj = fill_switch(V_j / Vvoid_j, L.fill_begin, L.fill_end);
  // Both switches flat at 1 (or both at 0), as in every cell below S_0: the blend is that
  // value whatever the weight (a·1 + (1 − a)·1 is 1 exactly, 1 − a being exact for a in
  // [1/2, 1]), and the V derivatives are the signed zeros c·w·(±0) gives for any weight
  // w ≥ 0, so the tanh is skipped and the result is the one below bit for bit.
  if (fi.v == fj.v && fi.d == 0.0 && fj.d == 0.0 && (fi.v == 1.0 || fi.v == 0.0))
    return {c.v * fi.v, fi.v * c.d, c.v * fi.d / Vvoid_i, c.v * fj.d / Vvoid_j};
  const Limited a = receiver_weight(c.v, L.blend);
  // m = a f(receiver) + (1 − a) f(giver): the same expression on both sides of the face, so
  // Q_ji = −Q_ij bit for bit.
  const bool into_i = c.v >= 0.0;
  const double m = into_i ? a.v * fi.v + (1.0 - a.v) * fj.v : a.v * fj.v + (1.0 - a.v) * fi.v;
  const double w_i = into_i ? a.v : 1.0 - a.v; // weight of cell i's switch
  const double dg_dc = m + c.v * a.d * (fi.v - fj.v);
  return {c.v * m, dg_dc * c.d, c.v * w_i * fi.d / Vvoid_i, c.v * (1.0 - w_i) * fj.d / Vvoid_j};
}

/// Boundary face with a fixed flux q of known sign (inflow > 0 when `inflow`): link cap, then
/// the fill switch (inflow) or the floor switch (outflow) of the boundary cell.
inline LimitedFlux limit_boundary(const FluxLimits& L, double q, bool inflow, double V_i,
                                  double Vvoid_i) {
  const Limited c = link_cap(q, L.link_cap);
  if (inflow) {
    const Limited f = fill_switch(V_i / Vvoid_i, L.fill_begin, L.fill_end);
    return {c.v * f.v, c.d * f.v, c.v * f.d / Vvoid_i, 0.0};
  }
  const Limited h = floor_switch(V_i, L.floor, L.floor_band);
  return {c.v * h.v, c.d * h.v, c.v * h.d, 0.0};
}

/// One transfer of the literal pass: an interior pair (the unlimited flux q into cell i from
/// cell j) or, with j = kBoundary, a boundary pair of cell i (q > 0 inflow, q < 0 outflow).
struct LiteralTransfer {
  static constexpr std::size_t kBoundary = static_cast<std::size_t>(-1);
  std::size_t i = 0;
  std::size_t j = kBoundary;
  double q = 0.0; ///< [volume/time]
};

/// What the literal pass did to the sample's water: `boundary` came in through the boundary
/// pairs (negative: went out) before their clamps, `destroyed` was removed by those clamps
/// (negative: created, by the outflow floor). The sample gains boundary − destroyed.
struct LiteralOutcome {
  double boundary = 0.0, destroyed = 0.0;
};

/// The authors' liquid_transfer() taken literally, on the cell waters V (updated in place),
/// the transfers in the order given, each with the waters its predecessors left:
///   interior pair: d = q dt capped at ±link_cap dt; the giver keeps at least `floor` of water;
///     the receiver fills to at most fill_end of its void (d = fill_end V_void − V when it would
///     pass it, which takes water back from a receiver already above it); V_i += d, V_j −= d
///     (exactly conservative);
///   boundary pair: d = min(|q| dt, link_cap dt); inflow adds d and cuts the cell back to
///     fill_end of its void (the excess is destroyed); outflow removes d, floored at `floor`.
inline LiteralOutcome literal_pass(std::span<double> V, std::span<const double> Vvoid,
                                   std::span<const LiteralTransfer> transfers, double dt,
                                   const FluxLimits& L) {
  LiteralOutcome out;
  const double cap = L.link_cap * dt;
  for (const LiteralTransfer& t : transfers) {
    const std::size_t i = t.i;
    if (t.j == LiteralTransfer::kBoundary) {
      const double d = std::min(std::abs(t.q) * dt, cap);
      if (t.q > 0.0) {
        V[i] += d;
        out.boundary += d;
        const double full = L.fill_end * Vvoid[i];
        if (V[i] > full) {
          out.destroyed += V[i] - full;
          V[i] = full;
        }
      } else if (t.q < 0.0) {
        V[i] -= d;
        out.boundary -= d;
        if (V[i] < L.floor) {
          out.destroyed -= L.floor - V[i];
          V[i] = L.floor;
        }
      }
      continue;
    }
    const std::size_t j = t.j;
    double d = std::clamp(t.q * dt, -cap, cap); // into i
    if (d > 0.0 && V[j] - L.floor < d)
      d = V[j] - L.floor;
    if (d < 0.0 && V[i] - L.floor < -d)
      d = -(V[i] - L.floor);
    const double full_i = L.fill_end * Vvoid[i], full_j = L.fill_end * Vvoid[j];
    if (d > 0.0 && V[i] >= full_i - d)
      d = full_i - V[i];
    if (d < 0.0 && V[j] >= full_j + d)
      d = -(full_j - V[j]);
    V[i] += d;
    V[j] -= d;
  }
  return out;
}

} // namespace wetpack::transport
