// wetpack: water retention hysteresis in granular media. Initialise PETSc, run the scene the
// options describe, finalise. Bad input ends in one line and exit status 2; a failure inside
// PETSc in one line and exit status 1 (2 when PETSc says the input was wrong).
#include <petscsys.h>

#include <cstdio>

#include "wetpack/core/error.hpp"
#include "wetpack/scene/application.hpp"

static const char help[] =
    "wetpack: particle-water DEM of water retention hysteresis (Gan et al.).\n"
    "Configure with PETSc options, e.g. -options_file inputs/fig3b.opts; -help lists all.\n";

namespace {

bool is_input_error(PetscErrorCode code) {
  return code == PETSC_ERR_ARG_UNKNOWN_TYPE || code == PETSC_ERR_ARG_OUTOFRANGE ||
         code == PETSC_ERR_ARG_WRONG || code == PETSC_ERR_ARG_INCOMP ||
         code == PETSC_ERR_USER_INPUT || code == PETSC_ERR_FILE_OPEN ||
         code == PETSC_ERR_ARG_WRONGSTATE;
}

}  // namespace

int main(int argc, char** argv) {
  PetscErrorCode ierr = PetscInitialize(&argc, &argv, nullptr, help);
  if (ierr) {
    std::fprintf(stderr, "wetpack: error: PETSc could not start (bad -options_file?)\n");
    return 2;
  }
  wetpack::install_petsc_error_handler();
  int status = 0;
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  auto say = [&](const char* kind, const char* what) {
    if (rank == 0) std::fprintf(stderr, "wetpack: %s: %s\n", kind, what);
  };
  try {
    status = wetpack::scene::run_application(PETSC_COMM_WORLD);
  } catch (const wetpack::InputError& e) {
    say("error", e.what());
    status = 2;
  } catch (const wetpack::PetscFailure& e) {
    // PETSc errors may be raised on some ranks only: report here and stop every rank.
    std::fprintf(stderr, "wetpack: PETSc error: %s\n", e.what());
    status = is_input_error(e.code) ? 2 : 1;
    if (size > 1) MPI_Abort(PETSC_COMM_WORLD, status);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wetpack: failure: %s\n", e.what());
    status = 1;
    if (size > 1) MPI_Abort(PETSC_COMM_WORLD, status);
  }
  PetscPopErrorHandler();
  PetscFinalize();
  return status;
}
