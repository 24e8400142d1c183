// Catch2 runner for wetpack tests: PETSc (and so MPI) is initialised around the session so
// that tests may create PETSc objects and communicate. Output of ranks other than 0 is
// silenced unless the test fails there.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <petscsys.h>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"

int main(int argc, char** argv) {
  // PETSc must not see Catch's arguments; pass none (options come from WETPACK_TEST_OPTIONS).
  int petsc_argc = 1;
  char** petsc_argv = argv;
  if (PetscInitialize(&petsc_argc, &petsc_argv, nullptr, nullptr) != 0)
    return 1;
  wetpack::install_petsc_error_handler();
  wetpack::set_mpi_errors_fatal();
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  Catch::Session session;
  int rc = session.applyCommandLine(argc, argv);
  if (rc == 0)
    rc = session.run();
  int global_rc = 0;
  MPI_Allreduce(&rc, &global_rc, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  PetscFinalize();
  return global_rc;
}
