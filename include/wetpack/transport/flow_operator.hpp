// The transport operator (MODEL.md §4–§5): a water state in, the residual and the derivative
// factors of the product-form Jacobian out. For trial water V (owned and ghost cells) measured
// against the committed step base (topology, θ^n, V_br^n, W, V^n) it evaluates the bridges,
// the suction ψ_i and ∂ψ/∂V, and the flux terms of the current loading:
//
//   R_i(V) = V_i − V_i^n − Δt [ Σ_faces Q + B_i ],     J = I − Δt (G·D + H),
//   G = ∂(Q+B)/∂ψ,  D = ∂ψ/∂V,  H = ∂(Q+B)/∂V at fixed ψ (through A_ij).
//
// It holds no state of the run: what it computes goes to the FlowEval the caller owns, so
// whatever evaluated last decides nothing (the committed state lives in WaterState). Its only
// PETSc object is the ghosted ψ it exchanges.
#pragma once
#include <algorithm>
#include <petscmat.h>

#include <cstdint>
#include <span>
#include <vector>

#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/test_fault.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/boundary_faces.hpp"
#include "wetpack/transport/bridge_network.hpp"
#include "wetpack/transport/loading.hpp"
#include "wetpack/transport/nonfinite_record.hpp"
#include "wetpack/transport/residual_terms.hpp"
#include "wetpack/transport/transport_params.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {

/// Whether an evaluation computes the derivatives the Jacobian needs (With) or the values alone
/// (Without: bridges, ψ, Δu, fluxes — the same numbers bit for bit — for an explicit step and
/// the diagnostics; the derivative fields are then 0).
enum class Derivatives : bool { Without, With };

/// What a trial evaluation is measured against: the committed state of the step. Not owned.
struct StepBase {
  const BridgeNetwork& bridges;  ///< topology, θ^n, V_br^n
  std::span<const double> W;     ///< weight sums of owned and ghost cells (fixed in a step)
  std::span<const double> V_old; ///< V^n of owned and ghost cells
};

/// Everything the operator computes at one water state.
struct FlowEval {
  BridgeEval bridges;            ///< per face: V_br, θ^{n+1}, F, A and their derivatives
  std::vector<double> psi;       ///< ψ of owned and ghost cells
  std::vector<double> dpsi_self; ///< ∂ψ_i/∂V_i per owned cell
  std::vector<double> dpsi_face; ///< ∂ψ_i/∂V_j per face of an owned cell
  std::vector<double> du;        ///< entrapped-air pressure Δu_i per owned cell
  FaceFluxes faces;              ///< the flux terms' per-face results
  std::vector<double> flux;      ///< Σ Q + B per owned cell
  std::vector<double> water;     ///< V_w of owned and ghost cells (kept only with the limiters on)
  /// dpsi_self, dpsi_face hold ∂ψ (false after a values-only evaluation: then they, and the
  /// derivative fields of `bridges` and `faces`, are empty).
  bool derivatives = false;
  /// Sized for `graph`, zeroed; the derivative fields only With (else emptied).
  void resize(const geometry::CellGraph& graph, Derivatives d = Derivatives::With);
  /// The values of `e` (bridges, ψ, Δu, fluxes, water), without its derivatives: what a
  /// committed state keeps (a values-only evaluation's storage).
  void assign_values(const FlowEval& e);
};

/// A matrix on the face graph (row i: i and its face neighbours through the faces `keep` holds,
/// every face when it is empty), preallocated exactly and filled with structural zeros so
/// products and colourings see the whole pattern.
MatHandle face_graph_matrix(MPI_Comm comm, const geometry::CellGraph& g,
                            const std::vector<std::uint8_t>& keep = {});

/// The factors G, D, H of the product-form Jacobian on the face graph (exact preallocation).
struct JacobianFactors {
  MatHandle G, D, H;
  /// Three matrices with the face-graph pattern of `graph` (through the faces `keep` holds),
  /// filled with structural zeros.
  JacobianFactors(MPI_Comm comm, const geometry::CellGraph& graph,
                  const std::vector<std::uint8_t>& keep = {});
};

class FlowOperator {
public:
  /// Not owned: graph.
  FlowOperator(MPI_Comm comm, const geometry::CellGraph& graph, const water::WaterParams& water,
               const TransportParams& params);
  FlowOperator(const FlowOperator&) = delete;
  FlowOperator& operator=(const FlowOperator&) = delete;

  /// The graph's face distances and normals changed (grains moved between tessellations):
  /// the per-face constants that depend on them (capillary weights, the interior term's
  /// height differences) are computed again.
  void refresh_geometry();

  /// Rebuilds the boundary and source terms for `loading`.
  void set_loading(const Loading& loading);
  const Loading& loading() const { return loading_; }
  /// Counts set_loading calls: a cached flux evaluation is valid for one generation only.
  std::uint64_t loading_generation() const { return loading_generation_; }

  /// Bridges and suction at water V (owned + ghost) from `base` into `out` (ψ ghosts
  /// exchanged: collective). `fault` poisons the bridge forces of grain 0 (tests). Without
  /// derivatives only the values are computed (BridgeNetwork::evaluate_values; ψ from the
  /// capillary weights of the faces, computed once per graph).
  void evaluate_suction(const StepBase& base, std::span<const double> V, FlowEval& out,
                        TestFault::Kind fault = TestFault::Kind::None,
                        Derivatives d = Derivatives::With);
  /// The flux terms of the current loading at out's suction and bridges: out.faces, out.flux.
  /// Without derivatives only out.faces.Q, out.faces.source and out.flux are computed (the
  /// same numbers; the other per-face fields are 0).
  void evaluate_fluxes(const BridgeNetwork& bridges, FlowEval& out,
                       Derivatives d = Derivatives::With) const;
  /// evaluate_suction then evaluate_fluxes.
  void evaluate(const StepBase& base, std::span<const double> V, FlowEval& out,
                TestFault::Kind fault = TestFault::Kind::None) {
    evaluate_suction(base, V, out, fault);
    evaluate_fluxes(base.bridges, out);
  }
  /// The residual entry of owned cell i: storage − Δt (Σ Q + B).
  static double residual(const FlowEval& e, std::size_t i, double V, double V_old, double dt) {
    return StorageTerm::residual(V, V_old) - dt * e.flux[i];
  }
  /// G, D, H from an evaluation with fluxes. Non-finite rows are noted in `record` and left
  /// in. `fault` poisons grain 0's row of D (tests).
  void assemble_factors(const BridgeNetwork& bridges, const FlowEval& e, JacobianFactors& out,
                        NonfiniteRecord& record,
                        TestFault::Kind fault = TestFault::Kind::None) const;
  /// J = I − Δt (G·D + H) into J (its pattern from MatMatMult(G, D) on the same factors).
  static void form_jacobian(const JacobianFactors& f, double dt, Mat J);

  /// Row i of G, D and H in the order assemble_factors inserts it: column 0 is i itself, then
  /// one column per face of i in face order (global rows; a neighbour met on two faces comes
  /// twice and its entries add up). Reused buffers.
  struct FactorRow {
    std::vector<PetscInt> cols;
    std::vector<PetscScalar> g, d, h;
  };
  /// Fills `out` with row i of the factors at evaluation `e`; false when an entry is not
  /// finite. `fault` poisons grain 0's diagonal of D (tests).
  bool factor_row(const BridgeNetwork& bridges, const FlowEval& e, std::size_t i, FactorRow& out,
                  TestFault::Kind fault = TestFault::Kind::None) const;

  const geometry::CellGraph& graph() const { return graph_; }
  const BoundaryFaces& boundary_faces() const { return faces_; }
  const water::WaterParams& water() const { return water_; }
  double void_total() const { return void_total_; } ///< Σ V_void over all ranks
  double cell_total() const { return cell_total_; } ///< Σ V_cell over all ranks

private:
  void configure_terms();
  void set_capillary_weights();
  /// The cell water the pressures read: under -transport_limit_literal at most fill_end of the
  /// void (the authors' code clamps S at 0.995 for its pressures only; a cell that moving grains
  /// overfilled keeps its water, -mech_overfill keep), else V itself.
  double pressure_water(double V, double V_void) const {
    return params_.limits.literal ? std::min(V, params_.limits.fill_end * V_void) : V;
  }

  MPI_Comm comm_;
  const geometry::CellGraph& graph_; // not owned
  water::WaterParams water_;
  TransportParams params_;
  Loading loading_;
  std::uint64_t loading_generation_ = 0;
  BoundaryFaces faces_; ///< named boundary face sets of graph_
  InternalFluxTerm internal_;
  FixedFluxBoundary fixed_flux_;
  ReservoirBoundary reservoir_;
  HomogeneousSource source_;
  double void_total_ = 0.0, cell_total_ = 0.0;
  VecHandle psi_;                        ///< ghosted ψ (the exchange of an evaluation)
  std::vector<double> capillary_weight_; ///< s ℓ / (3 V_cell) per face (water::capillary_weight)
  std::vector<water::BridgeTerm> terms_; ///< per-cell workspace of evaluate_suction
  std::vector<double> dpsi_other_;
  mutable FactorRow row_; ///< workspace of assemble_factors
  PetscLogStage stage_bridges_ = 0;
};

/// Ghost exchange of a ghosted vector (collective).
void ghost_update(Vec v);
/// Owned and ghost values of a ghosted vector.
void local_values(Vec v, std::size_t n_local, std::vector<double>& out);

} // namespace wetpack::transport
