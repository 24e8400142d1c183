// The terms of the backward-Euler water residual (MODEL.md §4 eq. 9–10, §5), one object each:
//
//   R_i = [V_w,i − V_w,i^n]  −  Δt [ Σ_{j, interior} Q_ij + Σ_{boundary faces of i} Q_b + B_i ]
//         storage                  internal flux         fixed flux / reservoir     source
//
// A flux term evaluates the flux law (water_flux.hpp) on its faces and reports, per face, the
// flux into the owned cell and ∂Q/∂ψ_i, ∂Q/∂ψ_j, ∂Q/∂A; the assembler sums them per cell in
// face order (residual) and builds J = I − Δt (G·D + H) from them, with G = ∂Q/∂ψ and
// H = ∂Q/∂A · ∂A/∂V. Terms are concrete types looping over their own face lists (no virtual
// call per face); each brackets its work in a PetscLogEvent. Boundary terms act on named
// boundary face sets (boundary_faces.hpp).
#pragma once
#include <petsclog.h>

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/boundary_faces.hpp"
#include "wetpack/transport/bridge_network.hpp"
#include "wetpack/transport/flux_limits.hpp"

namespace wetpack::transport {

/// The log event of a residual term called `name` (registered under the class "wetpack
/// transport" when called; call it once per term, e.g. into a function-local static).
PetscLogEvent term_event(const char* name);

/// Brackets a scope in a log event (the term's share of -log_view).
struct EventScope {
  explicit EventScope(PetscLogEvent e);
  ~EventScope();
  EventScope(const EventScope&) = delete;
  EventScope& operator=(const EventScope&) = delete;
  PetscLogEvent e_;
};

/// What a flux term reads at one trial state. Not owned: everything.
struct TermState {
  const geometry::CellGraph& graph;
  const BridgeNetwork& bridges;   ///< which faces carry a bridge
  const BridgeEval& eval;         ///< A, dA/dV_i, dA/dV_j per face
  std::span<const double> psi;    ///< suction of owned and ghost cells
  std::span<const double> V = {}; ///< water of owned and ghost cells (read by the limiters only)
};

/// Per-face contributions of all flux terms at one state, and the per-cell sources.
struct FaceFluxes {
  std::vector<double> Q, dQ_dpsi_i, dQ_dpsi_j, dQ_dA; ///< per face of an owned cell
  /// Direct dependence on the cell waters (flux limiters only; empty otherwise).
  std::vector<double> dQ_dV_i, dQ_dV_j;
  std::vector<std::uint8_t> used; ///< a term acted on the face
  std::vector<double> source;     ///< B_i of sources, per owned cell
  /// The derivative fields and `used` are filled (reset and add); false after reset_values.
  bool derivatives = false;
  /// Zeroes everything for `n_faces` faces and `n_owned` cells; dQ_dV_i, dQ_dV_j only when
  /// `limited` (the flux limiters are on), else they are emptied.
  void reset(std::size_t n_faces, std::size_t n_owned, bool limited = true);
  /// Zeroes Q and source for a values-only evaluation (the terms' add_values): the derivative
  /// fields and `used` are emptied (their memory freed).
  void reset_values(std::size_t n_faces, std::size_t n_owned);
  /// Q and source of `f`, without the derivative fields and `used` (emptied).
  void assign_values(const FaceFluxes& f);
  /// Adds a face flux (from water_flux.hpp) to face f.
  void add(std::size_t f, double Q, double dpsi_i, double dpsi_j, double dA) {
    this->Q[f] += Q;
    dQ_dpsi_i[f] += dpsi_i;
    dQ_dpsi_j[f] += dpsi_j;
    dQ_dA[f] += dA;
    used[f] = 1;
  }
  /// Adds a limited face flux: the unlimited law's derivatives scaled by ∂Q/∂q, plus the
  /// limiter's own dependence on the cell waters.
  void add_limited(std::size_t f, const LimitedFlux& l, double dpsi_i, double dpsi_j, double dA) {
    add(f, l.Q, l.dQ_dq * dpsi_i, l.dQ_dq * dpsi_j, l.dQ_dq * dA);
    dQ_dV_i[f] += l.dQ_dV_i;
    dQ_dV_j[f] += l.dQ_dV_j;
  }
};

/// Storage V_w,i − V_w,i^n: its residual entry and its (unit) diagonal in J.
struct StorageTerm {
  static double residual(double V, double V_old) { return V - V_old; }
  static constexpr double diagonal = 1.0; ///< ∂R_i/∂V_w,i of the storage
};

/// Internal flux Q_ij = (K0 A_ij/ℓ_ij)[(ψ_i − ψ_j) − ρg (z_i − z_j)] on every interior face.
class InternalFluxTerm {
public:
  InternalFluxTerm() = default;
  /// K0 [1/(pressure time)], ρg [pressure/length]; faces: the interior ones of `faces`.
  /// With limits.on, the capdem limiters (flux_limits.hpp) act on every face.
  InternalFluxTerm(const geometry::CellGraph& graph, const BoundaryFaces& faces, double K0,
                   double rho_g, const FluxLimits& limits = {});
  /// The height differences z_i − z_j again from the graph's (moved) distances and normals.
  void refresh_geometry(const geometry::CellGraph& graph);
  /// The void volumes of owned and ghost cells (the graph holds the owned ones only), which
  /// the limiters read on both sides of a face. Needed with limits.on.
  void set_void_volumes(std::vector<double> v) { void_ = std::move(v); }
  void add(const TermState& s, FaceFluxes& out) const { apply<true>(s, out); }
  /// The fluxes alone: out.Q[f] += Q (the same numbers as add; no derivative, no `used`).
  void add_values(const TermState& s, FaceFluxes& out) const { apply<false>(s, out); }

private:
  template <bool Derivatives> void apply(const TermState& s, FaceFluxes& out) const;
  double K0_ = 0.0, rho_g_ = 0.0;
  FluxLimits limits_;
  std::vector<int> face_, cell_;    ///< interior faces and their owned cells
  std::vector<double> dz_;          ///< z_i − z_j = −ℓ n_z per interior face
  std::vector<int> interior_index_; ///< per face of an owned cell: its index in face_, or −1
  std::vector<double> void_;        ///< V_void of owned and ghost cells (limiters only)
};

/// Whether a boundary term feeds its cells or empties them.
enum class Sense { Inflow, Outflow };

/// The authors' fixed flux s K0 A Δp on each bridged face of a boundary set (s = +1 inflow,
/// −1 outflow).
class FixedFluxBoundary {
public:
  FixedFluxBoundary() = default;
  /// Not owned: set (lives in the BoundaryFaces of the problem). With limits.on, the capdem
  /// limiters (flux_limits.hpp: link cap, fill switch on inflow, floor switch on outflow).
  FixedFluxBoundary(const BoundaryFaceSet& set, double K0, double delta_p, Sense sense,
                    const FluxLimits& limits = {})
      : set_(&set), K0_(K0), delta_p_(delta_p), sign_(sense == Sense::Inflow ? +1 : -1),
        limits_(limits) {}
  void add(const TermState& s, FaceFluxes& out) const { apply<true>(s, out); }
  /// The fluxes alone: out.Q[f] += Q (the same numbers as add; no derivative, no `used`).
  void add_values(const TermState& s, FaceFluxes& out) const { apply<false>(s, out); }

private:
  template <bool Derivatives> void apply(const TermState& s, FaceFluxes& out) const;
  const BoundaryFaceSet* set_ = nullptr; // not owned
  double K0_ = 0.0, delta_p_ = 0.0;
  int sign_ = +1; ///< the flux law's sign of `sense`
  FluxLimits limits_;
};

/// Reservoir boundary Q_b = (K0 A_b/ℓ_b)(ψ_i − ψ_res) on each bridged face of a set: the
/// water exchanged with a reservoir held at suction ψ_res (at the cell's height).
class ReservoirBoundary {
public:
  ReservoirBoundary() = default;
  /// Not owned: set.
  ReservoirBoundary(const BoundaryFaceSet& set, double K0, double psi_reservoir)
      : set_(&set), K0_(K0), psi_res_(psi_reservoir) {}
  void add(const TermState& s, FaceFluxes& out) const { apply<true>(s, out); }
  /// The fluxes alone: out.Q[f] += Q (the same numbers as add; no derivative, no `used`).
  void add_values(const TermState& s, FaceFluxes& out) const { apply<false>(s, out); }

private:
  template <bool Derivatives> void apply(const TermState& s, FaceFluxes& out) const;
  const BoundaryFaceSet* set_ = nullptr; // not owned
  double K0_ = 0.0, psi_res_ = 0.0;
};

/// Homogeneous source B_i = rate V_void,i / Σ V_void (MODEL.md §5): rate > 0 wets, < 0 drains.
class HomogeneousSource {
public:
  HomogeneousSource() = default;
  /// rate [volume/time], signed; void_total = Σ_i V_void,i over all ranks.
  HomogeneousSource(double rate, double void_total) : rate_(rate), void_total_(void_total) {}
  void add(const geometry::CellGraph& graph, FaceFluxes& out) const;

private:
  double rate_ = 0.0, void_total_ = 1.0;
};

} // namespace wetpack::transport
