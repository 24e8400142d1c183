// The grain-id LU ordering of the reproducible direct solve (see grain_ordering.hpp).
#include "wetpack/transport/grain_ordering.hpp"

#include <petscmat.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "wetpack/core/petsc_error.hpp"

namespace wetpack::transport {
namespace {

/// Grain id of each global row (set_grain_ordering_rows). A MatOrdering function takes no
/// context, so the table is the process's; the flow problem that uses the ordering sets it.
std::vector<std::int64_t>& row_gids() {
  static std::vector<std::int64_t> gids;
  return gids;
}

PetscErrorCode grain_ordering(Mat A, MatOrderingType, IS* row, IS* col) {
  PetscFunctionBeginUser;
  const std::vector<std::int64_t>& gid = row_gids();
  PetscInt m = 0, n = 0;
  PetscCall(MatGetSize(A, &m, &n));
  if (m != n || m != static_cast<PetscInt>(gid.size()))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
            "the wetpack_grain ordering is for the flow solver's gathered matrix (%" PetscInt_FMT
            " rows recorded, the matrix has %" PetscInt_FMT " x %" PetscInt_FMT ")",
            static_cast<PetscInt>(gid.size()), m, n);
  // by_gid[k]: the row of the k-th smallest grain id; B(k, l) = A(by_gid[k], by_gid[l]).
  std::vector<PetscInt> by_gid(static_cast<std::size_t>(m));
  std::iota(by_gid.begin(), by_gid.end(), PetscInt{0});
  std::sort(by_gid.begin(), by_gid.end(), [&](PetscInt a, PetscInt b) {
    return gid[static_cast<std::size_t>(a)] < gid[static_cast<std::size_t>(b)];
  });
  IS p = nullptr;
  PetscCall(ISCreateGeneral(PETSC_COMM_SELF, m, by_gid.data(), PETSC_USE_POINTER, &p));
  PetscCall(ISSetPermutation(p));
  Mat B = nullptr;
  PetscCall(MatPermute(A, p, p, &B));
  PetscCall(ISDestroy(&p));
  IS r = nullptr, c = nullptr;
  PetscCall(MatGetOrdering(B, MATORDERINGND, &r, &c));
  PetscCall(MatDestroy(&B));
  const PetscInt* nd = nullptr;
  PetscCall(ISGetIndices(r, &nd));
  std::vector<PetscInt> order(static_cast<std::size_t>(m));
  for (PetscInt k = 0; k < m; ++k)
    order[static_cast<std::size_t>(k)] = by_gid[static_cast<std::size_t>(nd[k])];
  PetscCall(ISRestoreIndices(r, &nd));
  PetscCall(ISDestroy(&r));
  PetscCall(ISDestroy(&c));
  PetscCall(ISCreateGeneral(PETSC_COMM_SELF, m, order.data(), PETSC_COPY_VALUES, row));
  PetscCall(ISSetPermutation(*row));
  PetscCall(ISDuplicate(*row, col));
  PetscCall(ISSetPermutation(*col));
  PetscFunctionReturn(0);
}

} // namespace

void register_grain_ordering() {
  static bool registered = false;
  if (registered)
    return;
  WP_PETSC(MatOrderingRegister(grain_ordering_name, grain_ordering));
  registered = true;
}

void set_grain_ordering_rows(MPI_Comm comm, const geometry::CellGraph& graph) {
  int size = 0;
  MPI_Comm_size(comm, &size);
  const int n_owned = static_cast<int>(graph.n_owned);
  std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
  MPI_Allgather(&n_owned, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r)
    displs[static_cast<std::size_t>(r)] =
        displs[static_cast<std::size_t>(r) - 1] + counts[static_cast<std::size_t>(r) - 1];
  // Rows are contiguous per rank, in rank order (number_rows): rank r's owned cells are rows
  // displs[r] ... in their local order.
  std::vector<std::int64_t>& gids = row_gids();
  gids.assign(static_cast<std::size_t>(graph.n_global), -1);
  MPI_Allgatherv(graph.gid.data(), n_owned, MPI_INT64_T, gids.data(), counts.data(), displs.data(),
                 MPI_INT64_T, comm);
}

} // namespace wetpack::transport
