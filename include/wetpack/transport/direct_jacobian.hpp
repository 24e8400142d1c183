// J = I − Δt (G·D + H) assembled directly into the Jacobian's values on one rank, without the
// matrices G, D, H, MatMatMult, MatAXPY and MatShift of the product form (MODEL.md §4–§5).
//
// It does the product form's arithmetic in the product form's order, so J is bit for bit the
// product form's (checked by a test): the factors' entries are summed per face-graph entry in
// assemble_factors' insertion order (MatSetValues with ADD_VALUES after MatZeroEntries), each
// entry (i,k) of G·D sums G_ij D_jk over the columns j of G's row i in ascending order from 0
// (what PETSc's SeqAIJ product does), then J = (G·D)(−Δt), + (−Δt) H, + 1 on the diagonal.
// What is computed once per graph: the positions of every G_ij D_jk, H_ij and diagonal term
// in J's value array (the symbolic part); per Newton iteration only the values.
//
// One rank only: row j of D for a ghost cell j lives on another rank (the product form's
// MatMatMult fetches it), so with several ranks FlowProblem keeps the product form.
#pragma once
#include <petscmat.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "wetpack/core/test_fault.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/nonfinite_record.hpp"

namespace wetpack::transport {

class DirectJacobian {
public:
  /// The positions for `graph` (one rank: no ghost cells) in J, a SeqAIJ matrix with the
  /// pattern of the product G·D on the face graph (what FlowProblem's J has) through the faces
  /// `keep` holds (all when it is empty). A face left out must never hold a bridge (its G, D
  /// and H entries are then zero; FlowProblem checks it where bridges can appear outside the
  /// pattern). Not owned: graph.
  DirectJacobian(const geometry::CellGraph& graph, Mat J,
                 const std::vector<std::uint8_t>& keep = {});

  /// J = I − Δt (G·D + H) at evaluation `e` (with fluxes) into J's values. Non-finite rows
  /// are noted in `record` and left in; `fault` poisons grain 0's row of D (tests).
  void assemble(const FlowOperator& op, const BridgeNetwork& bridges, const FlowEval& e, double dt,
                Mat J, NonfiniteRecord& record, TestFault::Kind fault = TestFault::Kind::None);

private:
  const geometry::CellGraph& graph_; // not owned
  // The face-graph pattern of G, D and H: per row sorted unique columns (local cells).
  std::vector<int> fptr_, fcell_;
  /// per row and inserted column (1 + degree): its entry in fcell_, or fcell_.size() (a slot
  /// past the pattern that takes a left-out face's zeros)
  std::vector<int> insert_;
  std::vector<int> insert_ptr_;
  std::vector<double> gv_, dv_, hv_; ///< values of G, D, H on the face-graph pattern
  // In J's value array: every product term in the summation order, every H entry, diagonals.
  /// Per row i: for each G entry (i,j) and each entry of D's row j, the product term's entry
  /// in J's row i, as an offset from the row's first entry (row_start_[i]); 16 bits, as no
  /// row of J has 65536 entries (~225 terms per row: half the memory of absolute positions).
  std::vector<std::uint16_t> prod_off_;
  std::vector<std::size_t> prod_ptr_;
  std::vector<PetscInt> row_start_; ///< per row: its first entry in J's value array
  std::vector<int> h_pos_;          ///< per face-graph entry
  std::vector<int> diag_pos_;       ///< per row
  PetscInt nnz_ = 0;                ///< nonzeros of J
  FlowOperator::FactorRow row_;
};

} // namespace wetpack::transport
