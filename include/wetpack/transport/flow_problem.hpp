// The implicit water transport on the distributed cell graph (MODEL.md §4), one backward-Euler
// step at a time:
//
//   R_i(V) = V_w,i − V_w,i^n − Δt [ Σ_j Q_ij(V) + B_i(V) ],
//   Q_ij  = (K0 A_ij / ℓ_ij) [ (ψ_i − ψ_j) − ρg (z_i − z_j) ]   (Q_ij = −Q_ji),
//
// with the water volume V_w of every cell as the primary unknown: it is the conserved
// quantity, so internal transfer cancels exactly in Σ_i R_i, and ψ_i depends on the water of
// i's neighbours (bridge volumes) and on the angles, so suction could not be inverted cell by
// cell anyway. The residual is the sum of three terms (storage, internal flux, boundary
// flux). The Jacobian is the exact product form
//
//   J = I − Δt [ G · D + H ],  G = ∂(Q+B)/∂ψ, D = ∂ψ/∂V, H = ∂(Q+B)/∂V at fixed ψ (via A_ij),
//
// where G, D and H live on the Voronoi face graph (neighbours only, exact preallocation) and
// the product reaches the neighbours of neighbours. Its structure is fixed by the
// tessellation, so AMG set-ups and FD colourings are reused across steps and topology changes.
// The terms themselves (storage, internal flux, fixed-flux and reservoir boundaries on named
// boundary face sets, homogeneous source) are objects of residual_terms.hpp on one flux law
// (water_flux.hpp); this class sums them and owns the PETSc side.
#pragma once
#include <petscsnes.h>

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "wetpack/core/test_fault.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/boundary_faces.hpp"
#include "wetpack/transport/bridge_network.hpp"
#include "wetpack/transport/residual_terms.hpp"
#include "wetpack/transport/state_remap.hpp"
#include "wetpack/transport/transport_params.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {

/// How water enters or leaves the sample (MODEL.md §5). Chosen by the scene controller.
struct Loading {
  enum class Mode { Closed, FixedFlux, Reservoir, Homogeneous };
  Mode mode = Mode::Closed;
  int direction = +1;     ///< +1 wetting (top inflow), −1 drainage (bottom outflow)
  double delta_p = 0.01;  ///< fixed-flux driving: K0 A Δp per boundary bridge
  double psi_reservoir = 0.0;  ///< reservoir suction (wetting: top, drainage: bottom)
  double rate = 0.0;      ///< homogeneous: total water rate, split by void volume [volume/time]
};

/// Sample-level numbers of a state (reductions over all ranks).
struct SampleState {
  double water = 0.0, void_volume = 0.0, cell_volume = 0.0;
  double saturation = 0.0;     ///< S_r
  double psi = 0.0;            ///< eq. (7)
  double sum_F_ell = 0.0, sum_du_V = 0.0;
  double boundary_rate = 0.0;  ///< Σ_i B_i at this state [volume/time]
  double max_S = 0.0, min_S = 1.0;
  std::int64_t bridges = 0;
};

class FlowProblem {
 public:
  /// Builds vectors, matrices and the SNES (prefix "flow_") for `graph`. Not owned: graph
  /// (the caller keeps it alive and unchanged until rebind() or the end).
  FlowProblem(MPI_Comm comm, const geometry::CellGraph& graph, const water::WaterParams& water,
              const TransportParams& params);
  /// The same, sharing the ownership of `graph` (what a Sample that re-tessellates hands out).
  FlowProblem(MPI_Comm comm, std::shared_ptr<const geometry::CellGraph> graph,
              const water::WaterParams& water, const TransportParams& params);
  ~FlowProblem();
  FlowProblem(const FlowProblem&) = delete;
  FlowProblem& operator=(const FlowProblem&) = delete;

  /// Sets every cell to saturation S (owned cells) and forms the initial bridges.
  void set_uniform_saturation(double S);
  /// Sets the owned water volumes directly (restart, tests) and forms bridges if `form`.
  void set_water(std::span<const double> V_owned, bool form);

  /// The committed state by grain id (water, predictor, committed bridges): what a new
  /// tessellation or a checkpoint must carry over (transport/state_remap.hpp).
  TransportState state() const;
  /// Sets the committed state from `s` by grain id on the current graph: water and predictor
  /// of every owned cell (a missing grain is a RunError), the bridges of the pairs that are
  /// still faces with their θ^n, and V_br^n rebuilt with this topology (MODEL.md §2). With
  /// `keep_references` the stored V_br^n of the surviving faces replace the rebuilt ones
  /// (exact restarts at another rank count). Loading, inflow and statistics are untouched.
  /// Collective.
  void restore_state(const TransportState& s, bool keep_references = false);
  /// Moves onto a new cell graph of the same grains (after Sample::tessellate): rebuilds the
  /// vectors, matrices, terms and the SNES for `graph` and remaps the committed state by grain
  /// id (restore_state). The loading, inflow, statistics and fault stay. On an unchanged
  /// tessellation the next step is bit for bit the one without rebind. Collective.
  void rebind(std::shared_ptr<const geometry::CellGraph> graph);
  /// The same for a graph the caller keeps alive (not owned).
  void rebind(const geometry::CellGraph& graph);

  /// Sets the loading; a change of direction also drops the predictor (the last step's
  /// change points the wrong way after a turning point).
  void set_loading(const Loading& loading);
  const Loading& loading() const { return loading_; }

  struct StepResult {
    bool converged = false;
    int snes_iterations = 0, ksp_iterations = 0;
    std::string reason;
    double max_dS = 0.0;       ///< max |ΔS_i| of the step
    double boundary_in = 0.0;  ///< water that entered through boundaries/sources in the step
  };
  /// Tries one step of length dt from the committed state; on success the new water is held
  /// as the trial state until accept() or reject().
  StepResult try_step(double dt);
  /// Commits the trial state: angles, V_br^n, topology (rupture/formation), W, mass balance.
  void accept();
  /// Drops the trial state.
  void reject();

  /// Forward-Euler trial step (baseline): V^{n+1} = V^n + dt (ΣQ + B)(V^n).
  StepResult try_explicit_step(double dt);
  /// Estimate of the forward-Euler stability limit 2 / ‖J_flux‖_∞ at the committed state.
  double explicit_stability_limit();

  /// Sample numbers at the committed state.
  SampleState sample_state();
  /// Per-owned-cell suction ψ_i and saturation at the committed state.
  void cell_fields(std::vector<double>& S, std::vector<double>& psi, std::vector<double>& du);
  /// Bridge evaluation at the committed state (per face of owned cells).
  const BridgeEval& committed_bridges();

  /// Bridge-steps accumulated over accepted steps (each bridge counted once per step).
  struct BridgeStatistics {
    std::int64_t bridge_steps = 0;
    std::int64_t outside_calibration = 0;  ///< v > 0.05 or θ > 50° (Soulié's fit extrapolated)
    std::int64_t area_fallbacks = 0;       ///< toroidal area rule fell back to the authors'
  };
  /// Totals over all ranks (collective).
  BridgeStatistics bridge_statistics() const;

  /// This rank's share of the statistics (restart: the totals go to rank 0, zero elsewhere).
  const BridgeStatistics& local_statistics() const { return stats_; }
  void set_local_statistics(const BridgeStatistics& s) { stats_ = s; }

  /// Predictor memory for exact restarts: V^n − V^{n−1} of the owned cells (grain order of
  /// the graph) and its Δt (0: no predictor for the next step).
  std::vector<double> predictor_change() const;
  double predictor_dt() const { return last_dt_; }
  /// Restores the predictor memory (after set_water and set_loading, which drop it).
  void set_predictor(std::span<const double> change_owned, double last_dt);

  /// Non-finite values (NaN, Inf) met in residuals, Jacobians or solved states since the last
  /// call, as one line naming the place, the cells (grain ids) and the bridges (grain-id
  /// pairs); empty when none. Collective (gathers the first few of every rank); clears them.
  std::string take_nonfinite_report();
  /// Test-only: poison the trial solves that follow (core/test_fault.hpp); None stops it.
  void set_fault(TestFault::Kind kind) { fault_ = kind; }

  /// Total water added through boundaries and sources since the start.
  double inflow_cumulative() const { return inflow_cumulative_; }
  void set_inflow_cumulative(double v) { inflow_cumulative_ = v; }

  const geometry::CellGraph& graph() const { return *graph_; }
  /// The named boundary face sets (top, bottom) the boundary terms act on.
  const BoundaryFaces& boundary_faces() const { return faces_; }
  BridgeNetwork& bridges() { return bridges_; }
  const BridgeNetwork& bridges() const { return bridges_; }
  SNES snes() const { return snes_; }
  Vec water() const { return V_; }

  /// Residual and Jacobian at `X` for the current dt (tests: -snes_test_jacobian etc.).
  PetscErrorCode form_function(Vec X, Vec F);
  PetscErrorCode form_jacobian(Vec X, Mat Amat, Mat P);

 private:
  /// Creates everything that depends on `graph` (constructor, rebind); release() frees it.
  void bind(const geometry::CellGraph& graph);
  void release();
  void ghost_update(Vec v);
  void local_values(Vec v, std::vector<double>& out);  // owned + ghost values
  bool in_domain(const std::vector<double>& V) const;
  /// ψ_i, ∂ψ_i/∂V for owned cells at `Vloc` (bridge eval in `be`); ψ ghosts updated.
  void compute_suction(const std::vector<double>& Vloc, BridgeEval& be);
  /// Runs the flux terms of the current loading at the current suction (needs ψ ghosts)
  /// into face_fluxes_.
  void evaluate_terms(const BridgeEval& be);
  /// Fluxes Σ Q + B per owned cell at the current suction (needs ψ ghosts).
  void compute_fluxes(const BridgeEval& be, std::vector<double>& flux);
  /// Rebuilds the boundary and source terms for loading_.
  void configure_terms();
  /// G, D, H of the product-form Jacobian from the terms' per-face derivatives (call
  /// evaluate_terms first) and the bridge evaluation.
  void assemble_factors(const BridgeEval& be);
  void refresh_topology();
  /// Records the non-finite cells and bridges of owned cell i (eval `be`) under `where`.
  void note_nonfinite(const char* where, std::size_t i, const BridgeEval& be);
  /// Test-only: the poisoned values of `fault_` for the trial evaluation `be`.
  void poison_bridges(BridgeEval& be) const;
  static PetscErrorCode precheck(SNESLineSearch ls, Vec X, Vec Y, PetscBool* changed, void* ctx);

  MPI_Comm comm_;
  const geometry::CellGraph* graph_ = nullptr;  // not owned (or held by graph_owner_)
  std::shared_ptr<const geometry::CellGraph> graph_owner_;  ///< set when shared, else empty
  water::WaterParams water_;
  TransportParams params_;
  BridgeNetwork bridges_;
  Loading loading_;
  BoundaryFaces faces_;  ///< named boundary face sets of graph_
  InternalFluxTerm internal_;
  FixedFluxBoundary fixed_flux_;
  ReservoirBoundary reservoir_;
  HomogeneousSource source_;
  FaceFluxes face_fluxes_;  ///< per-face results of the last evaluate_terms

  Vec V_ = nullptr;      ///< committed water (ghosted)
  Vec V_old_ = nullptr;  ///< V^n of the step being solved (ghosted)
  Vec X_ = nullptr;      ///< trial water (ghosted work copy)
  Vec psi_ = nullptr;    ///< suction (ghosted)
  Vec W_ = nullptr;      ///< bridge weight sums (ghosted)
  Vec trial_ = nullptr;  ///< solution of the last try_step
  Vec F_ = nullptr, lower_ = nullptr, upper_ = nullptr;
  Vec last_change_ = nullptr;  ///< V^n − V^{n−1} of the last accepted step (predictor)
  double last_dt_ = 0.0;       ///< its Δt (0: no predictor yet)
  bool is_vi_ = false;         ///< the SNES is a variational-inequality solver
  Mat G_ = nullptr, D_ = nullptr, H_ = nullptr, J_ = nullptr;
  SNES snes_ = nullptr;
  double dt_ = 0.0;

  std::vector<double> Vloc_, Vold_loc_, Wloc_, psi_loc_, dpsi_self_, dpsi_face_, du_, flux_;
  BridgeEval eval_, committed_eval_;
  std::vector<water::BridgeTerm> terms_;  ///< per-cell workspace of compute_suction
  std::vector<double> dpsi_other_;
  bool committed_eval_valid_ = false;
  double inflow_cumulative_ = 0.0, trial_inflow_ = 0.0;
  double void_total_ = 0.0, cell_total_ = 0.0;  ///< Σ V_void, Σ V_cell (fixed by the graph)
  BridgeStatistics stats_;
  std::string nonfinite_where_;  ///< first place a non-finite value was seen ("" none)
  std::vector<std::int64_t> nonfinite_cells_;
  std::vector<std::pair<std::int64_t, std::int64_t>> nonfinite_bridges_;
  TestFault::Kind fault_ = TestFault::Kind::None;  ///< test-only injection
  PetscLogStage stage_bridges_ = 0, stage_residual_ = 0, stage_jacobian_ = 0, stage_solve_ = 0;
};

}  // namespace wetpack::transport
