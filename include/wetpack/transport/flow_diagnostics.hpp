// Read-only diagnostics of the committed transport state: sample numbers (S_r, ψ of eq. 7,
// boundary rate), per-cell fields, the bridge evaluation of the committed state and the bridge
// statistics. It evaluates the committed state into its own cache (kept until the committed
// state changes, WaterState::revision) and never touches a trial or the solver.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <span>
#include <vector>

#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/water_state.hpp"

namespace wetpack::transport {

/// Sample-level numbers of a state (reductions over all ranks).
struct SampleState {
  double water = 0.0, void_volume = 0.0, cell_volume = 0.0;
  double saturation = 0.0; ///< S_r
  double psi = 0.0;        ///< eq. (7)
  double sum_F_ell = 0.0, sum_du_V = 0.0;
  double boundary_rate = 0.0; ///< Σ_i B_i at this state under the current loading [volume/time]
  double max_S = 0.0, min_S = 1.0;
  std::int64_t bridges = 0;
};

class FlowDiagnostics {
public:
  /// Not owned: op (its ψ exchange is used), state.
  FlowDiagnostics(MPI_Comm comm, FlowOperator& op, const WaterState& state);

  /// Sample numbers at the committed state (collective).
  SampleState sample_state();
  /// Sample numbers of the water V (owned + ghost values) on the committed topology, with its
  /// evaluation `e` (bridges and Δu; boundary_rate from e.flux when `fluxes`, else 0).
  /// Collective.
  SampleState sample_of(const FlowEval& e, std::span<const double> V, bool fluxes) const;
  /// Per-owned-cell saturation, suction ψ_i and air pressure Δu_i at the committed state.
  void cell_fields(std::vector<double>& S, std::vector<double>& psi, std::vector<double>& du);
  /// The same of the water V (owned + ghost values) with its evaluation `e` (a state inside a
  /// step: FlowProblem::within_water, within_eval). Local: no communication.
  void cell_fields_of(const FlowEval& e, std::span<const double> V, std::vector<double>& S,
                      std::vector<double>& psi, std::vector<double>& du) const;
  /// Bridge evaluation at the committed state (per face of owned cells; collective on first use).
  const BridgeEval& committed_bridges() { return committed().bridges; }
  /// Totals of the state's bridge statistics over all ranks (collective).
  BridgeStatistics bridge_statistics() const;

  /// The evaluation of the committed state (suction and bridges; values only, derivative
  /// fields 0 unless adopted from a trial), recomputed after a change (collective then).
  FlowEval& committed();
  /// committed() with the flux terms of the current loading evaluated (once per state and
  /// loading; collective when recomputed).
  FlowEval& committed_with_fluxes();
  /// Takes `e` (swapped with the cache) as the evaluation of the committed state. The caller
  /// guarantees, on every rank at once, that a fresh evaluation would give the same values:
  /// the trial evaluation of a step whose commit changed no bridge (same W, V_br^n = V_br,
  /// ΔX = 0 so θ stays). Its derivative fields are the trial's (a fresh evaluation would
  /// take the one-sided angle derivative at ΔX = 0); no reader of the committed evaluation
  /// uses them. `with_fluxes`: e's flux terms are those of the current loading.
  void adopt(FlowEval& e, bool with_fluxes);

private:
  MPI_Comm comm_;
  FlowOperator* op_;        // not owned
  const WaterState* state_; // not owned
  FlowEval cache_;
  std::uint64_t cache_revision_ = 0;
  bool cache_valid_ = false;
  bool fluxes_valid_ = false;
  std::uint64_t fluxes_loading_ = 0;      ///< the loading generation of the cached fluxes
  mutable std::vector<double> sum_terms_; ///< sample_of's terms (kept: no allocation per call)
};

} // namespace wetpack::transport
