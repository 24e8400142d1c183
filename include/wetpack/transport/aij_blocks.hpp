// The diagonal and off-diagonal blocks of an AIJ matrix, for the assemblies that write J's value
// arrays themselves (FactorAssembly, DirectJacobian).
#pragma once
#include <petscmat.h>

#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"

namespace wetpack::transport {

/// MPIAIJ: its two SeqAIJ blocks and the off-diagonal block's global columns (garray, sorted);
/// SeqAIJ: itself and no B. With the matrix's row and column ownership ranges.
struct AijBlocks {
  Mat A = nullptr, B = nullptr;
  const PetscInt* garray = nullptr;
  PetscInt rstart = 0, cstart = 0, cend = 0;
};

/// Throws RunError (naming `who`) when M is not an AIJ matrix.
inline AijBlocks aij_blocks(Mat M, const char* who) {
  AijBlocks b;
  PetscBool mpi = PETSC_FALSE;
  WP_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(M), MATMPIAIJ, &mpi));
  if (mpi) {
    WP_PETSC(MatMPIAIJGetSeqAIJ(M, &b.A, &b.B, &b.garray));
  } else {
    PetscBool seq = PETSC_FALSE;
    WP_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(M), MATSEQAIJ, &seq));
    if (!seq)
      throw RunError(std::string(who) + ": the matrix must be AIJ");
    b.A = M;
  }
  PetscInt rend = 0;
  WP_PETSC(MatGetOwnershipRange(M, &b.rstart, &rend));
  WP_PETSC(MatGetOwnershipRangeColumn(M, &b.cstart, &b.cend));
  return b;
}

} // namespace wetpack::transport
