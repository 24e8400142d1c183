// The product-form Jacobian's factors written straight into their AIJ value arrays (any rank
// count): the same numbers, bit for bit, as FlowOperator::assemble_factors (MatSetValues with
// ADD_VALUES after MatZeroEntries) followed by FlowOperator::form_jacobian (MatMatMult, MatScale,
// MatAXPY of H with SUBSET_NONZERO_PATTERN, MatShift), without the per-entry column searches
// and the assemblies: the position of every inserted entry of G, D, H in its row's diagonal
// (A) or off-diagonal (B) block, and of every entry of H in J, is found once per graph.
//
// On two ranks at 160k grains the Jacobian stage took 3.9 s with MatSetValues and MatAXPY
// (1.0 s of it MatAXPY: PETSc 3.18 adds H row by row through MatSetValues for MPIAIJ and a
// subset pattern), more than the whole one-rank Jacobian; 1.9 s with this (README "Scaling").
#pragma once
#include <petscmat.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "wetpack/core/test_fault.hpp"
#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/nonfinite_record.hpp"

namespace wetpack::transport {

class FactorAssembly {
public:
  /// Positions for `f` (three matrices of the face-graph pattern of `graph`, through the faces
  /// `*keep` holds: all without it) and for the product matrix J = G·D (its pattern as
  /// MatMatMult made it). A face left out must never hold a bridge (its entries are then
  /// zero; FlowProblem checks it where bridges can appear outside the pattern). Not owned:
  /// graph, op.
  FactorAssembly(const FlowOperator& op, const JacobianFactors& f, Mat J,
                 const std::vector<std::uint8_t>* keep = nullptr);

  /// G, D, H at evaluation `e` (assemble_factors' numbers), then J = I − Δt (G·D + H).
  void assemble(const BridgeNetwork& bridges, const FlowEval& e, double dt, JacobianFactors& f,
                Mat J, NonfiniteRecord& record, TestFault::Kind fault = TestFault::Kind::None);

private:
  /// A value position: ≥ 0 in the diagonal block's array, < 0: −1 − position in the
  /// off-diagonal block's.
  using Pos = std::int64_t;
  /// The place of a left-out face's entry when its column is not in the pattern: skipped.
  static constexpr Pos kSkip = std::numeric_limits<Pos>::min();
  static Pos find(Mat Ad, Mat Ao, const PetscInt* garray, PetscInt cstart, PetscInt cend,
                  PetscInt local_row, PetscInt col);
  const FlowOperator& op_;
  PetscInt nnz_A_ = 0, nnz_B_ = 0; ///< values in G's (D's, H's) diagonal and off-diagonal blocks
  std::vector<Pos> insert_;        ///< per owned cell and row.cols entry (G, D, H alike)
  std::vector<std::size_t> insert_ptr_;  ///< per owned cell
  std::vector<Pos> h_in_j_A_, h_in_j_B_; ///< per value of H's A and B blocks: its place in J
  FlowOperator::FactorRow row_;
};

} // namespace wetpack::transport
