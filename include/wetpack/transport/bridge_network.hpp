// Capillary bridges on the directed faces of the owned cells (MODEL.md §2). Every face of an
// owned cell i towards j carries i's copy of bridge (i,j); when j is owned by another rank,
// that rank holds the mirror copy and evaluates it from the same numbers, so both agree
// without communication. Topology is frozen inside a hydraulic step and updated on accepted
// states only; the angle history is keyed by the grains' global ids so it survives
// re-tessellation, migration and restart.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/water_params.hpp"

namespace wetpack::transport {

/// Per-face bridge quantities at one trial water state, with the derivatives with respect to
/// the water of the face's own cell (i) and of its neighbour (j) that the Jacobian reads: of
/// the force (suction) and of the conduction area (flux). The volume's and the angle's own
/// derivatives enter those and are not kept (they took 4 of 12 doubles per face).
struct BridgeEval {
  std::vector<double> V;                   ///< bridge volume
  std::vector<double> theta;               ///< θ^{n+1} [rad]
  std::vector<double> F, dF_i, dF_j;       ///< Soulié force (total derivatives)
  std::vector<double> A, dA_i, dA_j;       ///< conduction area (total derivatives)
  std::vector<std::uint8_t> area_fallback; ///< toroidal rule fell back to the authors'
  /// The derivative fields hold the evaluation's derivatives (BridgeNetwork::evaluate); false
  /// after a values-only evaluation (evaluate_values), which leaves them empty.
  bool derivatives = false;
  /// Zeroes the values for `n_faces` faces, and the derivative fields too when
  /// `with_derivatives`; otherwise they are emptied (a values-only evaluation's storage).
  void resize(std::size_t n_faces, bool with_derivatives = true);
  /// Drops the derivative fields (emptied, their memory freed; derivatives = false).
  void drop_derivatives();
  /// The values of `e` (V, θ, F, A, the area fallback), without its derivatives.
  void assign_values(const BridgeEval& e);
};

/// One bridge's history for checkpoints and re-tessellation: the pair (lower id first).
struct BridgeRecord {
  std::int64_t gid_a = 0, gid_b = 0;
  double theta = 0.0;
};

/// One directed face's committed bridge state (exact restarts): the face of grain `gid_i`'s
/// cell towards grain `gid_j`, its committed angle θ^n and reference volume V_br^n.
struct DirectedBridge {
  std::int64_t gid_i = 0, gid_j = 0;
  double theta = 0.0, V_ref = 0.0;
};

class BridgeNetwork {
public:
  BridgeNetwork() = default;
  /// Sets up the per-face constants (weights, gaps, shares) for `graph`; no bridge active.
  BridgeNetwork(const geometry::CellGraph& graph, const water::WaterParams& params);

  /// Forms bridges on every face passing the formation rule at water `V_local` (owned+ghost)
  /// with θ = θ_min. Used for the initial state.
  void form_initial(std::span<const double> V_local);

  /// Rupture then formation on an accepted state (V_local owned+ghost, eval at that state).
  /// Returns the number of faces whose state changed. Newly formed bridges start at θ_min.
  int update_topology(std::span<const double> V_local, const BridgeEval& eval);

  /// W_i = Σ w over the active bridges of each owned cell (ghost entries are left to the
  /// caller's ghost exchange).
  void weight_sums(std::span<double> W_local) const;

  /// Evaluates every active face at trial water `V_local`, with W (owned+ghost) fixed for the
  /// step and V_prev (owned+ghost) the accepted water of the last step (pair driver).
  void evaluate(std::span<const double> V_local, std::span<const double> W_local,
                std::span<const double> V_prev_local, BridgeEval& out) const;

  /// The values alone (V, θ, F, A and the area fallback of every face, the same numbers bit for
  /// bit as evaluate) without their derivatives, whose fields are emptied (out.derivatives =
  /// false; a values-only evaluation holds no memory for them):
  /// what an explicit step and the diagnostics need. It runs over the active bridges listed
  /// once per topology, with the per-pair constants of the laws computed once per graph.
  void evaluate_values(std::span<const double> V_local, std::span<const double> W_local,
                       std::span<const double> V_prev_local, BridgeEval& out) const;

  /// The graph's face distances changed (the coupled mechanics moves them with the grains
  /// between tessellations): the gaps and the per-pair constants of the laws that depend on
  /// them are computed again, and the list of formable faces. Bridges, angles and V_br^n stay.
  void refresh_geometry();

  /// Commits θ^{n+1} and resets V_br^n to the current volumes (after an accepted step).
  void commit(const BridgeEval& eval);

  /// Rebuilds V_br^n with the current topology (after a topology change, so the jump of the
  /// other bridges of i and j does not turn their angles).
  void rebase(std::span<const double> V_local, std::span<const double> W_local);

  void restore(std::span<const BridgeRecord> records); ///< re-activates bridges by gid pair

  /// Active bridges of every owned face with their committed θ and V_br^n, per direction.
  std::vector<DirectedBridge> directed_state() const;
  /// Activates exactly the faces named in `records` (others inactive) with their θ; with
  /// `references` also sets V_br^n (call that after any rebase). Unknown pairs are ignored.
  void restore_directed(std::span<const DirectedBridge> records, bool references);

  const geometry::CellGraph& graph() const { return *graph_; }
  const water::WaterParams& params() const { return params_; }
  bool active(std::size_t f) const { return active_[f] != 0; }
  /// Whether face f's gap allows forms_bridge (at the current gaps): a face without it can hold
  /// a bridge only if one was restored or carried over onto it.
  bool can_form(std::size_t f) const { return can_form_[f] != 0; }
  double gap(std::size_t f) const { return gap_[f]; }
  double share(std::size_t f) const { return share_[f]; }
  double committed_theta(std::size_t f) const { return theta_[f]; }
  /// Bridges counted once (on the face whose own grain has the lower id).
  std::int64_t local_bridge_count() const;

  /// The active faces in ascending order (cell by cell, in each cell's face order), listed
  /// once per topology; those of owned cell i are active_faces()[active_begin(i)] up to
  /// active_faces()[active_begin(i + 1)] (exclusive).
  std::span<const int> active_faces() const { return active_faces_; }
  /// The face j→i of face f = i→j when both cells are owned here, else −1.
  int mirror(std::size_t f) const { return mirror_[f]; }
  int active_begin(std::size_t i) const { return active_begin_[i]; }
  /// The active faces the statistics count, each bridge once: its own grain id ≤ the other's
  /// (ascending).
  std::span<const int> counted_faces() const { return counted_; }
  /// max(R_i, R_j)³ of face f (the scale of the reduced volume v = V_br / R2³).
  double reduced_volume_scale(std::size_t f) const { return soulie_[f].R2_cubed; }
  /// The owned cell of face f.
  int owner(std::size_t f) const { return owner_cell_[f]; }

private:
  const geometry::CellGraph* graph_ = nullptr; // not owned
  water::WaterParams params_;
  /// The evaluation's copied faces from their mirrors (i and j swapped) and its inactive faces
  /// zeroed; the derivative fields too when `derivatives`.
  void copy_mirrors_and_clear_inactive(BridgeEval& out, bool derivatives) const;
  /// gap_, soulie_ and can_form_ of face f from the graph's distance.
  void set_gap(std::size_t f);
  std::vector<std::uint8_t> active_;
  std::vector<double> theta_, V_ref_, weight_, gap_, share_, R_i_, R_j_;
  std::vector<int> owner_cell_; ///< owned cell of each face
  /// The face j→i of face i→j when both cells are owned here (−1 otherwise): a pair is
  /// evaluated once, on its lower face, and copied to its mirror with i and j swapped.
  std::vector<int> mirror_;
  // Per-face constants of the laws (graph_'s faces; computed once in the constructor).
  std::vector<water::SoulieConstants> soulie_;
  std::vector<double> angle_rate_;     ///< α / R_eff³
  std::vector<std::uint8_t> can_form_; ///< the gap allows forms_bridge (the water decides)
  // The topology listed for evaluate_values (index_topology after every change of active_):
  // the faces evaluated, the faces copied from their mirror (in face order), the inactive, and
  // the inactive ones whose gap lets them form.
  std::vector<int> evaluated_, copied_, inactive_, formable_;
  std::vector<int> active_faces_, active_begin_, counted_;
  void index_topology();
};

} // namespace wetpack::transport
