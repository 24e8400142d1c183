// Direct assembly of J = I − Δt (G·D + H) on one rank (see direct_jacobian.hpp).
#include "wetpack/transport/direct_jacobian.hpp"

#include <algorithm>
#include <numeric>
#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"

namespace wetpack::transport {
DirectJacobian::DirectJacobian(const geometry::CellGraph& graph, Mat J,
                               const std::vector<std::uint8_t>& keep)
    : graph_(graph) {
  const std::size_t n = graph.n_owned;
  if (graph.n_local() != n)
    throw RunError("DirectJacobian: needs one rank (the graph has ghost cells)");
  // Local cell of each global row (one rank: rows are 0..n-1 in some order).
  std::vector<int> cell_of_row(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const PetscInt r = graph.row[i];
    if (r < 0 || r >= static_cast<PetscInt>(n))
      throw RunError("DirectJacobian: global rows are not 0..n-1");
    cell_of_row[static_cast<std::size_t>(r)] = static_cast<int>(i);
  }
  // The face-graph pattern, rows in local cell order, columns sorted by global row.
  fptr_.assign(n + 1, 0);
  insert_ptr_.assign(n + 1, 0);
  std::vector<PetscInt> cols, sorted;
  std::vector<char> kept;
  for (std::size_t i = 0; i < n; ++i) {
    cols.assign(1, graph.row[i]);
    kept.assign(1, 1);
    for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f) {
      cols.push_back(graph.row[graph.face_cell[f]]);
      kept.push_back(keep.empty() || keep[static_cast<std::size_t>(f)] ? 1 : 0);
    }
    sorted.clear();
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (kept[k])
        sorted.push_back(cols[k]);
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    // A left-out face's column still goes to its cell's entry when another face to the same
    // cell is kept (a zero added changes no sum); otherwise to the slot past the pattern.
    for (const PetscInt c : cols) {
      const auto at = std::lower_bound(sorted.begin(), sorted.end(), c);
      insert_.push_back(
          at != sorted.end() && *at == c ? fptr_[i] + static_cast<int>(at - sorted.begin()) : -1);
    }
    for (const PetscInt c : sorted)
      fcell_.push_back(cell_of_row[static_cast<std::size_t>(c)]);
    fptr_[i + 1] = static_cast<int>(fcell_.size());
    insert_ptr_[i + 1] = static_cast<int>(insert_.size());
  }
  const int past = static_cast<int>(fcell_.size());
  std::replace(insert_.begin(), insert_.end(), -1, past);
  gv_.assign(fcell_.size() + 1, 0.0);
  dv_.assign(fcell_.size() + 1, 0.0);
  hv_.assign(fcell_.size() + 1, 0.0);
  // J's pattern (rows and columns are global rows here).
  PetscInt nrows = 0;
  const PetscInt *ia = nullptr, *ja = nullptr;
  PetscBool done = PETSC_FALSE;
  WP_PETSC(MatGetRowIJ(J, 0, PETSC_FALSE, PETSC_FALSE, &nrows, &ia, &ja, &done));
  if (!done || nrows != static_cast<PetscInt>(n))
    throw RunError("DirectJacobian: J is not a one-rank AIJ matrix of the graph's size");
  nnz_ = ia[nrows];
  prod_ptr_.assign(n + 1, 0);
  row_start_.assign(n, 0);
  diag_pos_.assign(n, -1);
  h_pos_.assign(fcell_.size(), -1);
  bool found = true;
  // Offset within J's row of each column of the current row (−1 elsewhere): a dense map
  // set and cleared per row, instead of ~225 binary searches per row (the same offsets).
  std::vector<int> offset_of(n, -1);
  std::size_t terms = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int p = fptr_[i]; p < fptr_[i + 1]; ++p) {
      const auto j = static_cast<std::size_t>(fcell_[static_cast<std::size_t>(p)]);
      terms += static_cast<std::size_t>(fptr_[j + 1] - fptr_[j]);
    }
  prod_off_.reserve(terms);
  for (std::size_t i = 0; i < n; ++i) {
    const PetscInt r = graph.row[i], b = ia[r], e = ia[r + 1];
    if (e - b > 65536)
      throw RunError("DirectJacobian: a row of J has more than 65536 entries (use "
                     "-transport_jacobian product)");
    row_start_[i] = b;
    for (PetscInt k = b; k < e; ++k)
      offset_of[static_cast<std::size_t>(ja[k])] = static_cast<int>(k - b);
    const auto position = [&](PetscInt c) {
      const int o = offset_of[static_cast<std::size_t>(c)];
      return o < 0 ? -1 : static_cast<int>(b) + o;
    };
    diag_pos_[i] = position(r);
    for (int p = fptr_[i]; p < fptr_[i + 1]; ++p) {
      const int j = fcell_[static_cast<std::size_t>(p)];
      h_pos_[static_cast<std::size_t>(p)] = position(graph.row[j]);
      for (int q = fptr_[j]; q < fptr_[j + 1]; ++q) {
        const int o =
            offset_of[static_cast<std::size_t>(graph.row[fcell_[static_cast<std::size_t>(q)]])];
        found = found && o >= 0;
        prod_off_.push_back(static_cast<std::uint16_t>(o));
      }
    }
    prod_ptr_[i + 1] = prod_off_.size();
    for (PetscInt k = b; k < e; ++k)
      offset_of[static_cast<std::size_t>(ja[k])] = -1;
  }
  WP_PETSC(MatRestoreRowIJ(J, 0, PETSC_FALSE, PETSC_FALSE, &nrows, &ia, &ja, &done));
  const auto missing = [](int p) { return p < 0; };
  if (!found || std::any_of(h_pos_.begin(), h_pos_.end(), missing) ||
      std::any_of(diag_pos_.begin(), diag_pos_.end(), missing))
    throw RunError("DirectJacobian: J lacks an entry of the pattern of G·D + H + I");
  // Grown by push_back: up to twice their size (prod_off_ is reserved exactly).
  insert_.shrink_to_fit();
  fcell_.shrink_to_fit();
}

void DirectJacobian::assemble(const FlowOperator& op, const BridgeNetwork& bridges,
                              const FlowEval& e, double dt, Mat J, NonfiniteRecord& record,
                              TestFault::Kind fault) {
  const std::size_t n = graph_.n_owned;
  // The factors on the face-graph pattern, added in assemble_factors' order from zero.
  std::fill(gv_.begin(), gv_.end(), 0.0);
  std::fill(dv_.begin(), dv_.end(), 0.0);
  std::fill(hv_.begin(), hv_.end(), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!op.factor_row(bridges, e, i, row_, fault))
      record.note("Jacobian", i, graph_, bridges, e.bridges);
    const int* ins = insert_.data() + insert_ptr_[i];
    const std::size_t m = row_.cols.size();
    for (std::size_t k = 0; k < m; ++k) {
      const auto p = static_cast<std::size_t>(ins[k]);
      gv_[p] += row_.g[k];
      dv_[p] += row_.d[k];
      hv_[p] += row_.h[k];
    }
  }
  PetscScalar* a = nullptr;
  WP_PETSC(MatSeqAIJGetArray(J, &a));
  std::fill(a, a + nnz_, 0.0);
  // G·D: for each entry (i,j) of G in ascending column order, G_ij times D's row j.
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t* off = prod_off_.data() + prod_ptr_[i];
    PetscScalar* row = a + row_start_[i];
    for (int p = fptr_[i]; p < fptr_[i + 1]; ++p) {
      const double gij = gv_[static_cast<std::size_t>(p)];
      const int j = fcell_[static_cast<std::size_t>(p)];
      for (int q = fptr_[j]; q < fptr_[j + 1]; ++q)
        row[*off++] += gij * dv_[static_cast<std::size_t>(q)];
    }
  }
  const double s = -dt;
  for (PetscInt k = 0; k < nnz_; ++k)
    a[k] *= s;
  for (std::size_t p = 0; p < h_pos_.size(); ++p)
    a[h_pos_[p]] += s * hv_[p];
  for (std::size_t i = 0; i < n; ++i)
    a[diag_pos_[i]] += StorageTerm::diagonal;
  WP_PETSC(MatSeqAIJRestoreArray(J, &a));
}

} // namespace wetpack::transport
