// The product-form factors and J written into their value arrays (see factor_assembly.hpp).
#include "wetpack/transport/factor_assembly.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/aij_blocks.hpp"

namespace wetpack::transport {
namespace {

using Blocks = AijBlocks;

Blocks blocks(Mat M) {
  return aij_blocks(M, "FactorAssembly");
}

/// The value arrays of a matrix's diagonal and off-diagonal blocks, held for this object's
/// lifetime (MatSeqAIJGetArray[Read] in the constructor, the matching restore in the
/// destructor); b is null without an off-diagonal block.
template <bool Write> class BlockValues {
public:
  using Ptr = std::conditional_t<Write, PetscScalar*, const PetscScalar*>;
  explicit BlockValues(Mat M) : blk_(blocks(M)) {
    get(blk_.A, &a);
    if (blk_.B)
      get(blk_.B, &b);
  }
  ~BlockValues() {
    put(blk_.A, &a);
    if (blk_.B)
      put(blk_.B, &b);
  }
  BlockValues(const BlockValues&) = delete;
  BlockValues& operator=(const BlockValues&) = delete;
  Ptr a = nullptr, b = nullptr;

private:
  static void get(Mat M, Ptr* v) {
    if constexpr (Write)
      WP_PETSC(MatSeqAIJGetArray(M, v));
    else
      WP_PETSC(MatSeqAIJGetArrayRead(M, v));
  }
  static void put(Mat M, Ptr* v) { // no throw from a destructor
    if constexpr (Write)
      MatSeqAIJRestoreArray(M, v);
    else
      MatSeqAIJRestoreArrayRead(M, v);
  }
  Blocks blk_;
};

/// CSR arrays of a SeqAIJ block.
struct Csr {
  const PetscInt *ia = nullptr, *ja = nullptr;
  PetscInt n = 0;
};

Csr csr_of(Mat M) {
  Csr c;
  PetscBool done = PETSC_FALSE;
  WP_PETSC(MatGetRowIJ(M, 0, PETSC_FALSE, PETSC_FALSE, &c.n, &c.ia, &c.ja, &done));
  if (!done)
    throw RunError("FactorAssembly: cannot read an AIJ block's pattern");
  return c;
}

void restore(Mat M, Csr& c) {
  PetscBool done = PETSC_FALSE;
  WP_PETSC(MatRestoreRowIJ(M, 0, PETSC_FALSE, PETSC_FALSE, &c.n, &c.ia, &c.ja, &done));
}

/// Position of local column `c` in row r of `csr` (−1 if absent).
std::int64_t in_row(const Csr& csr, PetscInt r, PetscInt c) {
  const PetscInt* b = csr.ja + csr.ia[r];
  const PetscInt* e = csr.ja + csr.ia[r + 1];
  const PetscInt* p = std::lower_bound(b, e, c);
  return (p != e && *p == c) ? static_cast<std::int64_t>(p - csr.ja) : -1;
}

/// Position of global column `col` in local row r of the matrix with blocks `b` (A: ≥ 0,
/// B: −1 − position), or `absent`.
std::int64_t find_position(const Blocks& b, const Csr& a, const Csr& o, PetscInt nB, PetscInt r,
                           PetscInt col, std::int64_t absent) {
  if (col >= b.cstart && col < b.cend) {
    const std::int64_t p = in_row(a, r, col - b.cstart);
    if (p >= 0)
      return p;
  } else if (b.B) {
    const PetscInt* g = std::lower_bound(b.garray, b.garray + nB, col);
    if (g != b.garray + nB && *g == col) {
      const std::int64_t p = in_row(o, r, static_cast<PetscInt>(g - b.garray));
      if (p >= 0)
        return -1 - p;
    }
  }
  return absent;
}

/// find_position, throwing when the entry is absent.
std::int64_t position(const Blocks& b, const Csr& a, const Csr& o, PetscInt nB, PetscInt r,
                      PetscInt col) {
  constexpr std::int64_t absent = std::numeric_limits<std::int64_t>::min();
  const std::int64_t p = find_position(b, a, o, nB, r, col, absent);
  if (p != absent)
    return p;
  throw RunError("FactorAssembly: an entry is missing from a matrix's pattern");
}

PetscInt block_columns(Mat B) {
  PetscInt m = 0, n = 0;
  if (B)
    WP_PETSC(MatGetLocalSize(B, &m, &n));
  return n;
}

} // namespace

FactorAssembly::FactorAssembly(const FlowOperator& op, const JacobianFactors& f, Mat J,
                               const std::vector<std::uint8_t>* keep)
    : op_(op) {
  const geometry::CellGraph& g = op.graph();
  // G, D and H share one pattern (face_graph_matrix): the positions of G serve all three.
  const Blocks bg = blocks(f.G);
  Csr ga = csr_of(bg.A), go;
  if (bg.B)
    go = csr_of(bg.B);
  const PetscInt nBg = block_columns(bg.B);
  nnz_A_ = ga.ia[ga.n];
  nnz_B_ = bg.B ? go.ia[go.n] : 0;
  insert_ptr_.assign(g.n_owned + 1, 0);
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    const PetscInt r = g.row[i] - bg.rstart;
    insert_.push_back(position(bg, ga, go, nBg, r, g.row[i]));
    for (int k = g.face_begin[i]; k < g.face_begin[i + 1]; ++k) {
      if (!keep || (*keep)[static_cast<std::size_t>(k)]) {
        insert_.push_back(position(bg, ga, go, nBg, r, g.row[g.face_cell[k]]));
        continue;
      }
      // A left-out face: its zeros go to its cell's entry when another face kept it, else
      // nowhere (a zero left out of a sum changes no sum).
      insert_.push_back(find_position(bg, ga, go, nBg, r, g.row[g.face_cell[k]], kSkip));
    }
    insert_ptr_[i + 1] = insert_.size();
  }
  // H's values (its A and B blocks, in array order) and their places in J.
  const Blocks bj = blocks(J);
  Csr ja = csr_of(bj.A), jo;
  if (bj.B)
    jo = csr_of(bj.B);
  const PetscInt nBj = block_columns(bj.B);
  for (PetscInt r = 0; r < ga.n; ++r) {
    for (PetscInt p = ga.ia[r]; p < ga.ia[r + 1]; ++p)
      h_in_j_A_.push_back(position(bj, ja, jo, nBj, r, bg.cstart + ga.ja[p]));
    if (bg.B)
      for (PetscInt p = go.ia[r]; p < go.ia[r + 1]; ++p)
        h_in_j_B_.push_back(position(bj, ja, jo, nBj, r, bg.garray[go.ja[p]]));
  }
  restore(bg.A, ga);
  if (bg.B)
    restore(bg.B, go);
  restore(bj.A, ja);
  if (bj.B)
    restore(bj.B, jo);
}

void FactorAssembly::assemble(const BridgeNetwork& bridges, const FlowEval& e, double dt,
                              JacobianFactors& f, Mat J, NonfiniteRecord& record,
                              TestFault::Kind fault) {
  const geometry::CellGraph& g = op_.graph();
  {
    BlockValues<true> vg(f.G), vd(f.D), vh(f.H);
    PetscScalar* va[3] = {vg.a, vd.a, vh.a};
    PetscScalar* vb[3] = {vg.b, vd.b, vh.b};
    // MatZeroEntries, then each row's entries added in row.cols order (MatSetValues' ADD).
    for (int m = 0; m < 3; ++m) {
      std::fill(va[m], va[m] + nnz_A_, 0.0);
      if (vb[m])
        std::fill(vb[m], vb[m] + nnz_B_, 0.0);
    }
    for (std::size_t i = 0; i < g.n_owned; ++i) {
      if (!op_.factor_row(bridges, e, i, row_, fault))
        record.note("Jacobian", i, g, bridges, e.bridges);
      const Pos* pos = insert_.data() + insert_ptr_[i];
      const std::size_t n = row_.cols.size();
      const PetscScalar* v[3] = {row_.g.data(), row_.d.data(), row_.h.data()};
      for (std::size_t k = 0; k < n; ++k) {
        const Pos p = pos[k];
        if (p == kSkip)
          continue;
        for (int m = 0; m < 3; ++m) {
          if (p >= 0)
            va[m][p] += v[m][k];
          else
            vb[m][-1 - p] += v[m][k];
        }
      }
    }
  } // the arrays are restored before MatMatMult reads G and D
  // J = G·D, scaled by −Δt, plus −Δt H (MatAXPY's a·H_rc added to J_rc), plus the diagonal.
  WP_PETSC(MatMatMult(f.G, f.D, MAT_REUSE_MATRIX, PETSC_DEFAULT, &J));
  WP_PETSC(MatScale(J, -dt));
  {
    BlockValues<true> vj(J);
    const BlockValues<false> vh(f.H);
    const double a = -dt;
    auto add = [&](Pos p, double hv) {
      const double v = a * hv;
      if (p >= 0)
        vj.a[p] += v;
      else
        vj.b[-1 - p] += v;
    };
    for (std::size_t k = 0; k < h_in_j_A_.size(); ++k)
      add(h_in_j_A_[k], vh.a[k]);
    for (std::size_t k = 0; k < h_in_j_B_.size(); ++k)
      add(h_in_j_B_[k], vh.b[k]);
  }
  // MatShift also marks J as changed (its object state), which the preconditioner checks;
  // G, D and H are read only by MatMatMult, which takes their arrays as they are.
  WP_PETSC(MatShift(J, StorageTerm::diagonal));
}

} // namespace wetpack::transport
