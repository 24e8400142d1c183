// J = I − Δt (G·D + H) assembled directly into the Jacobian's values, on any number of ranks,
// without the matrices G, D, H, MatMatMult, MatAXPY and MatShift of the product form
// (MODEL.md §4–§5).
//
// Each entry (i,k) of G·D sums G_ij D_jk over the columns j of G's row i in ascending global
// row order from 0, then J = (G·D)(−Δt), + (−Δt) H, + 1 on the diagonal; the factors' entries
// are summed per face-graph entry in assemble_factors' insertion order. On one rank that is
// the product form's arithmetic in the product form's order (what PETSc's SeqAIJ product
// does), so J is bit for bit the product form's (checked by a test). On several ranks the
// product form's MPIAIJ product sums in another order, so the two agree to rounding.
//
// Row j of D for a ghost cell j belongs to j's owner: its pattern (global columns) is fetched
// once per graph and its values once per Jacobian, through a PetscSF from the owners' value
// arrays (the rows a rank's faces reach, nothing else). What is computed once per graph: J's
// pattern (every cell within two faces through the kept faces) and the place of every
// G_ij D_jk, H_ij and diagonal term in its row of J; per Newton iteration only the values.
#pragma once
#include <petscmat.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/test_fault.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/nonfinite_record.hpp"

namespace wetpack::transport {

class DirectJacobian {
public:
  /// The face-graph patterns of `graph` through the faces `keep` holds (all when it is empty)
  /// and the ghost cells' rows of D from their owners (collective on `comm`). A face left out
  /// must never hold a bridge (its G, D and H entries are then zero; FlowProblem checks it
  /// where bridges can appear outside the pattern). Not owned: graph.
  DirectJacobian(MPI_Comm comm, const geometry::CellGraph& graph,
                 const std::vector<std::uint8_t>& keep = {});

  /// J's pattern, the pattern of the product G·D (MatMatMult's symbolic product): row i holds
  /// every cell within two kept faces of i. AIJ (SeqAIJ on one rank), zero values, assembled
  /// (collective). Before locate() only.
  MatHandle matrix() const;

  /// The places of the terms in J, a matrix with matrix()'s pattern (local to each rank).
  /// Frees the set-up's column codes.
  void locate(Mat J);

  /// J = I − Δt (G·D + H) at evaluation `e` (with fluxes) into J's values (collective: the
  /// ghost rows of D). Non-finite rows are noted in `record` and left in; `fault` poisons
  /// grain 0's row of D (tests).
  void assemble(const FlowOperator& op, const BridgeNetwork& bridges, const FlowEval& e, double dt,
                Mat J, NonfiniteRecord& record, TestFault::Kind fault = TestFault::Kind::None);

private:
  // The constructor's steps: the owned rows' face-graph pattern (fcell_, dptr_, insert_), the
  // ghost cells' rows of D from their owners (dptr_'s ghost part, ghost_rows_; returns their
  // global columns), each D entry's column code and the value arrays.
  void face_pattern(const std::vector<std::uint8_t>& keep);
  std::vector<PetscInt> ghost_rows(const std::vector<PetscInt>& own_cols);
  void column_codes(const std::vector<PetscInt>& own_cols, const std::vector<PetscInt>& ghost_cols);
  MPI_Comm comm_;
  const geometry::CellGraph& graph_; // not owned
  // The face-graph pattern of G, D and H on the owned rows: per row sorted unique columns
  // (local cells, sorted by global row).
  std::vector<int> fcell_;
  /// Rows of D of every local cell, in dv_: the owned rows' entries [0, F) (dptr_[i] for owned
  /// i is row i's start in fcell_), then the ghost cells' rows [F, F + Gn) as their owners hold
  /// them; dptr_ has n_local + 1 entries. The slot past them (dptr_[n_local]) takes a left-out
  /// face's zeros.
  std::vector<int> dptr_;
  /// per row and inserted column (1 + degree): its entry in fcell_, or the slot past the rows
  std::vector<int> insert_;
  std::vector<int> insert_ptr_;
  std::vector<double> gv_, dv_, hv_; ///< values of G, D, H on the face-graph pattern
  SfHandle ghost_rows_;              ///< owned D entries [0, F) → the ghost rows [F, F + Gn)
  // Set-up only (freed by locate): each D entry's J column as a code, owned cells' columns
  // c − row_begin and the others n_owned + their index in ext_cols_ (sorted global rows).
  std::vector<int> dcode_;
  std::vector<PetscInt> ext_cols_;
  // In J's row i, concatenated [diagonal block's entries, off-diagonal block's entries]: the
  // offset of every product term in the summation order, every H entry, the diagonal. 16 bits,
  // as no row of J has 65536 entries (~225 terms per row: half the memory of positions).
  std::vector<std::uint16_t> prod_off_;
  std::vector<std::size_t> prod_ptr_;
  std::vector<std::uint16_t> h_off_;    ///< per face-graph entry
  std::vector<std::uint16_t> diag_off_; ///< per row
  /// per row + 1: its first entry in the diagonal / off-diagonal block's value array
  std::vector<PetscInt> a_start_, b_start_;
  std::vector<double> row_; ///< one row of J (several ranks: split into the two blocks)
  FlowOperator::FactorRow factor_;
};

} // namespace wetpack::transport
