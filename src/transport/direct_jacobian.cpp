// Direct assembly of J = I − Δt (G·D + H) on any number of ranks (see direct_jacobian.hpp).
#include "wetpack/transport/direct_jacobian.hpp"

#include <algorithm>
#include <memory>
#include <string>
#include <utility>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/aij_blocks.hpp"

namespace wetpack::transport {
namespace {

AijBlocks blocks(Mat M) {
  return aij_blocks(M, "DirectJacobian");
}

/// A SeqAIJ block's CSR arrays, restored when it goes out of scope.
class BlockPattern {
public:
  explicit BlockPattern(Mat M) : M_(M) {
    PetscBool done = PETSC_FALSE;
    WP_PETSC(MatGetRowIJ(M_, 0, PETSC_FALSE, PETSC_FALSE, &n, &ia, &ja, &done));
    if (!done)
      throw RunError("DirectJacobian: cannot read an AIJ block's pattern");
  }
  ~BlockPattern() {
    PetscBool done = PETSC_FALSE;
    MatRestoreRowIJ(M_, 0, PETSC_FALSE, PETSC_FALSE, &n, &ia, &ja, &done); // no throw
  }
  BlockPattern(const BlockPattern&) = delete;
  BlockPattern& operator=(const BlockPattern&) = delete;
  const PetscInt *ia = nullptr, *ja = nullptr;
  PetscInt n = 0;

private:
  Mat M_;
};

/// The root layout of the owned rows (n_owned per rank), destroyed when it goes out of scope.
class RowLayout {
public:
  RowLayout(MPI_Comm comm, PetscInt n) {
    WP_PETSC(PetscLayoutCreate(comm, &layout));
    WP_PETSC(PetscLayoutSetLocalSize(layout, n));
    WP_PETSC(PetscLayoutSetUp(layout));
  }
  ~RowLayout() { PetscLayoutDestroy(&layout); }
  RowLayout(const RowLayout&) = delete;
  RowLayout& operator=(const RowLayout&) = delete;
  PetscLayout layout = nullptr;
};

void bcast(PetscSF sf, MPI_Datatype unit, const void* root, void* leaf) {
  WP_PETSC(PetscSFBcastBegin(sf, unit, root, leaf, MPI_REPLACE));
  WP_PETSC(PetscSFBcastEnd(sf, unit, root, leaf, MPI_REPLACE));
}

} // namespace

DirectJacobian::DirectJacobian(MPI_Comm comm, const geometry::CellGraph& graph,
                               const std::vector<std::uint8_t>& keep)
    : comm_(comm), graph_(graph) {
  face_pattern(keep);
  std::vector<PetscInt> own_cols(fcell_.size());
  for (std::size_t q = 0; q < own_cols.size(); ++q)
    own_cols[q] = graph.row[static_cast<std::size_t>(fcell_[q])];
  column_codes(own_cols, ghost_rows(own_cols));
}

void DirectJacobian::face_pattern(const std::vector<std::uint8_t>& keep) {
  const geometry::CellGraph& graph = graph_;
  const std::size_t n = graph.n_owned;
  // The face-graph pattern, rows in local cell order, columns sorted by grain id: the order
  // G·D sums its terms in (assemble), which is then the same on every rank count (the global
  // rows are numbered rank by rank).
  dptr_.assign(n + 1, 0);
  insert_ptr_.assign(n + 1, 0);
  std::vector<std::pair<std::int64_t, int>> cols, sorted; // (grain id, local cell)
  std::vector<char> kept;
  const auto first_less = [](const auto& a, const auto& b) { return a.first < b.first; };
  for (std::size_t i = 0; i < n; ++i) {
    cols.assign(1, {graph.gid[i], static_cast<int>(i)});
    kept.assign(1, 1);
    for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f) {
      cols.emplace_back(graph.gid[static_cast<std::size_t>(graph.face_cell[f])],
                        graph.face_cell[f]);
      kept.push_back(keep.empty() || keep[static_cast<std::size_t>(f)] ? 1 : 0);
    }
    sorted.clear();
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (kept[k])
        sorted.push_back(cols[k]);
    std::sort(sorted.begin(), sorted.end(), first_less);
    sorted.erase(std::unique(sorted.begin(), sorted.end(),
                             [](const auto& a, const auto& b) { return a.first == b.first; }),
                 sorted.end());
    // A left-out face's column still goes to its cell's entry when another face to the same
    // cell is kept (a zero added changes no sum); otherwise to the slot past the pattern.
    for (const auto& c : cols) {
      const auto at = std::lower_bound(sorted.begin(), sorted.end(), c, first_less);
      insert_.push_back(at != sorted.end() && at->first == c.first
                            ? dptr_[i] + static_cast<int>(at - sorted.begin())
                            : -1);
    }
    for (const auto& c : sorted)
      fcell_.push_back(c.second);
    dptr_[i + 1] = static_cast<int>(fcell_.size());
    insert_ptr_[i + 1] = static_cast<int>(insert_.size());
  }
}

std::vector<PetscInt> DirectJacobian::ghost_rows(const std::vector<PetscInt>& own_cols) {
  const geometry::CellGraph& graph = graph_;
  const MPI_Comm comm = comm_;
  const std::size_t n = graph.n_owned, nl = graph.n_local();
  std::vector<PetscInt> ghost_cols;
  // The ghost cells' rows of D: their start and length in the owner's fcell_, through a star
  // forest over the rows; then one leaf per entry, which brings the columns now and the
  // values at every Jacobian.
  const std::size_t F = fcell_.size(), ng = nl - n;
  dptr_.resize(nl + 1, static_cast<int>(F));
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  if (ranks > 1) {
    SfHandle rows;
    {
      const RowLayout roots(comm, static_cast<PetscInt>(n));
      const std::vector<PetscInt> remote(graph.row.begin() + static_cast<std::ptrdiff_t>(n),
                                         graph.row.end());
      WP_PETSC(PetscSFCreate(comm, rows.out()));
      WP_PETSC(PetscSFSetGraphLayout(rows, roots.layout, static_cast<PetscInt>(ng), nullptr,
                                     PETSC_COPY_VALUES, remote.data()));
      WP_PETSC(PetscSFSetUp(rows));
    }
    std::vector<PetscInt> start(n), count(n), ghost_start(ng), ghost_count(ng);
    for (std::size_t i = 0; i < n; ++i) {
      start[i] = dptr_[i];
      count[i] = dptr_[i + 1] - dptr_[i];
    }
    bcast(rows, MPIU_INT, start.data(), ghost_start.data());
    bcast(rows, MPIU_INT, count.data(), ghost_count.data());
    PetscInt n_roots = 0, n_leaves = 0;
    const PetscInt* local = nullptr;
    const PetscSFNode* remote = nullptr;
    WP_PETSC(PetscSFGetGraph(rows, &n_roots, &n_leaves, &local, &remote));
    if (local != nullptr || n_leaves != static_cast<PetscInt>(ng))
      throw RunError("DirectJacobian: the ghost rows' star forest is not contiguous");
    std::vector<PetscSFNode> entries;
    for (std::size_t t = 0; t < ng; ++t) {
      dptr_[n + t + 1] = dptr_[n + t] + static_cast<int>(ghost_count[t]);
      for (PetscInt u = 0; u < ghost_count[t]; ++u)
        entries.push_back(PetscSFNode{remote[t].rank, ghost_start[t] + u});
    }
    WP_PETSC(PetscSFCreate(comm, ghost_rows_.out()));
    WP_PETSC(PetscSFSetGraph(ghost_rows_, static_cast<PetscInt>(F),
                             static_cast<PetscInt>(entries.size()), nullptr, PETSC_COPY_VALUES,
                             entries.data(), PETSC_COPY_VALUES));
    WP_PETSC(PetscSFSetUp(ghost_rows_));
    ghost_cols.resize(entries.size());
    bcast(ghost_rows_, MPIU_INT, own_cols.data(), ghost_cols.data());
  }
  return ghost_cols;
}

void DirectJacobian::column_codes(const std::vector<PetscInt>& own_cols,
                                  const std::vector<PetscInt>& ghost_cols) {
  const std::size_t n = graph_.n_owned, F = own_cols.size();
  // Each D entry's J column as a code: owned cells first, then the other columns in order.
  const std::size_t total = static_cast<std::size_t>(dptr_.back());
  const PetscInt lo = graph_.row_begin, hi = lo + static_cast<PetscInt>(n);
  const auto column = [&](std::size_t q) { return q < F ? own_cols[q] : ghost_cols[q - F]; };
  for (std::size_t q = 0; q < total; ++q)
    if (const PetscInt c = column(q); c < lo || c >= hi)
      ext_cols_.push_back(c);
  std::sort(ext_cols_.begin(), ext_cols_.end());
  ext_cols_.erase(std::unique(ext_cols_.begin(), ext_cols_.end()), ext_cols_.end());
  ext_cols_.shrink_to_fit();
  dcode_.resize(total);
  for (std::size_t q = 0; q < total; ++q) {
    const PetscInt c = column(q);
    dcode_[q] = c >= lo && c < hi
                    ? static_cast<int>(c - lo)
                    : static_cast<int>(n) +
                          static_cast<int>(std::lower_bound(ext_cols_.begin(), ext_cols_.end(), c) -
                                           ext_cols_.begin());
  }
  const int past = static_cast<int>(total);
  std::replace(insert_.begin(), insert_.end(), -1, past);
  gv_.assign(total + 1, 0.0);
  dv_.assign(total + 1, 0.0);
  hv_.assign(total + 1, 0.0);
  // Grown by push_back: up to twice their size.
  insert_.shrink_to_fit();
  fcell_.shrink_to_fit();
}

MatHandle DirectJacobian::matrix() const {
  // Two passes over the rows (the lengths for the preallocation, then the rows), so no copy of
  // the pattern is held beside the matrix.
  const std::size_t n = graph_.n_owned, n_codes = n + ext_cols_.size();
  if (dcode_.empty() && dptr_.back() > 0)
    throw RunError("DirectJacobian: matrix() after locate()");
  std::vector<char> seen(n_codes, 0);
  std::vector<int> codes;
  const auto row_codes = [&](std::size_t i) {
    codes.clear();
    for (int p = dptr_[i]; p < dptr_[i + 1]; ++p) {
      const auto j = static_cast<std::size_t>(fcell_[static_cast<std::size_t>(p)]);
      for (int q = dptr_[j]; q < dptr_[j + 1]; ++q) {
        const int c = dcode_[static_cast<std::size_t>(q)];
        if (!seen[static_cast<std::size_t>(c)]) {
          seen[static_cast<std::size_t>(c)] = 1;
          codes.push_back(c);
        }
      }
    }
    for (const int c : codes)
      seen[static_cast<std::size_t>(c)] = 0;
  };
  std::vector<PetscInt> d_nnz(n, 0), o_nnz(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    row_codes(i);
    for (const int c : codes)
      (c < static_cast<int>(n) ? d_nnz[i] : o_nnz[i]) += 1;
  }
  MatHandle J;
  const auto m = static_cast<PetscInt>(n);
  WP_PETSC(MatCreateAIJ(comm_, m, m, PETSC_DETERMINE, PETSC_DETERMINE, 0, d_nnz.data(), 0,
                        o_nnz.data(), J.out()));
  WP_PETSC(MatSetOption(J, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  std::vector<PetscInt> cols;
  std::vector<PetscScalar> zeros;
  const PetscInt lo = graph_.row_begin;
  for (std::size_t i = 0; i < n; ++i) {
    row_codes(i);
    cols.clear();
    for (const int c : codes)
      cols.push_back(c < static_cast<int>(n) ? lo + c : ext_cols_[static_cast<std::size_t>(c) - n]);
    std::sort(cols.begin(), cols.end());
    zeros.assign(cols.size(), 0.0);
    const PetscInt row = lo + static_cast<PetscInt>(i);
    WP_PETSC(MatSetValues(J, 1, &row, static_cast<PetscInt>(cols.size()), cols.data(), zeros.data(),
                          INSERT_VALUES));
  }
  WP_PETSC(MatAssemblyBegin(J, MAT_FINAL_ASSEMBLY));
  WP_PETSC(MatAssemblyEnd(J, MAT_FINAL_ASSEMBLY));
  return J;
}

void DirectJacobian::locate(Mat J) {
  const std::size_t n = graph_.n_owned, n_codes = n + ext_cols_.size();
  const AijBlocks blk = blocks(J);
  const BlockPattern A(blk.A);
  if (A.n != static_cast<PetscInt>(n))
    throw RunError("DirectJacobian: J's rows are not the graph's owned cells");
  std::vector<int> code_of_b; // the off-diagonal block's columns as codes
  std::unique_ptr<BlockPattern> B;
  if (blk.B) {
    B = std::make_unique<BlockPattern>(blk.B);
    PetscInt rows = 0, nb = 0;
    WP_PETSC(MatGetLocalSize(blk.B, &rows, &nb));
    for (PetscInt b = 0; b < nb; ++b) {
      const auto at = std::lower_bound(ext_cols_.begin(), ext_cols_.end(), blk.garray[b]);
      if (at == ext_cols_.end() || *at != blk.garray[b])
        throw RunError("DirectJacobian: J has a column outside the pattern of G·D + H + I");
      code_of_b.push_back(static_cast<int>(n) + static_cast<int>(at - ext_cols_.begin()));
    }
  }
  a_start_.assign(n + 1, 0);
  b_start_.assign(n + 1, 0);
  diag_off_.assign(n, 0);
  h_off_.assign(static_cast<std::size_t>(dptr_[n]), 0);
  prod_ptr_.assign(n + 1, 0);
  std::size_t terms = 0, longest = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int p = dptr_[i]; p < dptr_[i + 1]; ++p) {
      const auto j = static_cast<std::size_t>(fcell_[static_cast<std::size_t>(p)]);
      terms += static_cast<std::size_t>(dptr_[j + 1] - dptr_[j]);
    }
  prod_off_.clear();
  prod_off_.reserve(terms);
  // Offset within J's row (its two blocks concatenated) of each code of the current row (−1
  // elsewhere): a dense map set and cleared per row, instead of ~225 searches per row.
  std::vector<int> offset_of(n_codes, -1);
  bool found = true;
  const auto offset = [&](int code) {
    const int o = offset_of[static_cast<std::size_t>(code)];
    found = found && o >= 0;
    return static_cast<std::uint16_t>(o);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const PetscInt ab = A.ia[i], ae = A.ia[i + 1];
    const PetscInt bb = B ? B->ia[i] : 0, be = B ? B->ia[i + 1] : 0;
    const auto la = static_cast<std::size_t>(ae - ab), lb = static_cast<std::size_t>(be - bb);
    if (la + lb > 65536)
      throw RunError("DirectJacobian: a row of J has more than 65536 entries (use "
                     "-transport_jacobian product)");
    longest = std::max(longest, la + lb);
    a_start_[i] = ab;
    b_start_[i] = bb;
    for (PetscInt k = ab; k < ae; ++k)
      offset_of[static_cast<std::size_t>(A.ja[k])] = static_cast<int>(k - ab);
    for (PetscInt k = bb; k < be; ++k)
      offset_of[static_cast<std::size_t>(code_of_b[static_cast<std::size_t>(B->ja[k])])] =
          static_cast<int>(la) + static_cast<int>(k - bb);
    diag_off_[i] = offset(static_cast<int>(i));
    for (int p = dptr_[i]; p < dptr_[i + 1]; ++p) {
      h_off_[static_cast<std::size_t>(p)] = offset(dcode_[static_cast<std::size_t>(p)]);
      const auto j = static_cast<std::size_t>(fcell_[static_cast<std::size_t>(p)]);
      for (int q = dptr_[j]; q < dptr_[j + 1]; ++q)
        prod_off_.push_back(offset(dcode_[static_cast<std::size_t>(q)]));
    }
    prod_ptr_[i + 1] = prod_off_.size();
    for (PetscInt k = ab; k < ae; ++k)
      offset_of[static_cast<std::size_t>(A.ja[k])] = -1;
    for (PetscInt k = bb; k < be; ++k)
      offset_of[static_cast<std::size_t>(code_of_b[static_cast<std::size_t>(B->ja[k])])] = -1;
  }
  a_start_[n] = A.ia[n];
  b_start_[n] = B ? B->ia[n] : 0;
  if (!found)
    throw RunError("DirectJacobian: J lacks an entry of the pattern of G·D + H + I");
  row_.assign(blk.B ? longest : 0, 0.0); // one rank: J's rows are written in place
  std::vector<int>().swap(dcode_);
  std::vector<PetscInt>().swap(ext_cols_);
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
    if (!op.factor_row(bridges, e, i, factor_, fault))
      record.note("Jacobian", i, graph_, bridges, e.bridges);
    const int* ins = insert_.data() + insert_ptr_[i];
    const std::size_t m = factor_.cols.size();
    for (std::size_t k = 0; k < m; ++k) {
      const auto p = static_cast<std::size_t>(ins[k]);
      gv_[p] += factor_.g[k];
      dv_[p] += factor_.d[k];
      hv_[p] += factor_.h[k];
    }
  }
  // The ghost cells' rows of D, from their owners' values.
  if (ghost_rows_)
    bcast(ghost_rows_, MPIU_SCALAR, dv_.data(), dv_.data() + dptr_[n]);
  const AijBlocks blk = blocks(J);
  PetscScalar *a = nullptr, *b = nullptr;
  WP_PETSC(MatSeqAIJGetArray(blk.A, &a));
  if (blk.B)
    WP_PETSC(MatSeqAIJGetArray(blk.B, &b));
  const double s = -dt;
  for (std::size_t i = 0; i < n; ++i) {
    const auto la = static_cast<std::size_t>(a_start_[i + 1] - a_start_[i]);
    const auto len = la + static_cast<std::size_t>(b_start_[i + 1] - b_start_[i]);
    PetscScalar* row = b ? row_.data() : a + a_start_[i];
    std::fill(row, row + len, 0.0);
    // G·D: for each entry (i,j) of G in ascending grain-id order, G_ij times D's row j.
    const std::uint16_t* off = prod_off_.data() + prod_ptr_[i];
    for (int p = dptr_[i]; p < dptr_[i + 1]; ++p) {
      const double gij = gv_[static_cast<std::size_t>(p)];
      const auto j = static_cast<std::size_t>(fcell_[static_cast<std::size_t>(p)]);
      for (int q = dptr_[j]; q < dptr_[j + 1]; ++q)
        row[*off++] += gij * dv_[static_cast<std::size_t>(q)];
    }
    for (std::size_t k = 0; k < len; ++k)
      row[k] *= s;
    for (int p = dptr_[i]; p < dptr_[i + 1]; ++p)
      row[h_off_[static_cast<std::size_t>(p)]] += s * hv_[static_cast<std::size_t>(p)];
    row[diag_off_[i]] += StorageTerm::diagonal;
    if (b) {
      std::copy(row, row + la, a + a_start_[i]);
      std::copy(row + la, row + len, b + b_start_[i]);
    }
  }
  WP_PETSC(MatSeqAIJRestoreArray(blk.A, &a));
  if (blk.B) {
    WP_PETSC(MatSeqAIJRestoreArray(blk.B, &b));
    // The blocks' restores mark the blocks as changed, not J, whose state the preconditioner
    // checks: an assembly with nothing stashed marks it.
    WP_PETSC(MatAssemblyBegin(J, MAT_FINAL_ASSEMBLY));
    WP_PETSC(MatAssemblyEnd(J, MAT_FINAL_ASSEMBLY));
  }
}

} // namespace wetpack::transport
