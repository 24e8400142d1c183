// wetpack: water retention hysteresis in granular media. Initialise PETSc, run the scene the
// options describe, finalise. Bad input ends in one line and exit status 2; a failure inside
// PETSc in one line and exit status 1 (2 when PETSc says the input was wrong).
#include <petscsys.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/options_prescan.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/scene/application.hpp"
#include "wetpack/transport/nonlinear_solver.hpp"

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

/// Rank in the launcher's job before MPI is initialised (0 when not started by mpirun).
bool launcher_rank_zero() {
  for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* v = std::getenv(var))
      return std::string(v) == "0";
  return true;
}

} // namespace

int main(int argc, char** argv) {
  // Options files are read inside PetscInitialize, before any handler of ours exists: check
  // them first so that a missing file, a garbage line or an include cycle ends in one line.
  const std::string bad_options =
      wetpack::prescan_options(argc, argv, std::getenv("PETSC_OPTIONS"));
  if (!bad_options.empty()) {
    if (launcher_rank_zero())
      std::fprintf(stderr, "wetpack: error: %s\n", bad_options.c_str());
    return 2;
  }
  // ROMIO reports a full disk through HDF5 (one line); Open MPI's default OMPIO also prints
  // its own lines per rank. A user's explicit choice is kept.
  setenv("OMPI_MCA_io", "romio321", 0);
  PetscErrorCode ierr = PetscInitialize(&argc, &argv, nullptr, help);
  if (ierr) {
    if (launcher_rank_zero())
      std::fprintf(stderr, "wetpack: error: PETSc could not start (error %d)\n", ierr);
    return 2;
  }
  wetpack::install_petsc_error_handler();
  wetpack::set_mpi_errors_fatal(); // README "Architecture", error policy: MPI failures abort
  int status = 0;
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  auto say = [&](const char* kind, const char* what) {
    if (rank == 0)
      std::fprintf(stderr, "wetpack: %s: %s\n", kind, what);
  };
  try {
    status = wetpack::scene::run_application(PETSC_COMM_WORLD);
  } catch (const wetpack::InputError& e) {
    // Input errors are agreed on every rank (require_collective or identical option values).
    say("error", e.what());
    status = 2;
  } catch (const wetpack::RunError& e) {
    // Run failures are decided collectively too (reduced convergence and domain checks).
    say("error", e.what());
    status = 1;
  } catch (const wetpack::transport::SolverCallbackError& e) {
    // An exception inside a solver callback, rethrown after SNESSolve on the rank(s) where it
    // happened; the other ranks may still wait inside the solve, so more than one rank aborts.
    std::fprintf(stderr, "wetpack: error: %s\n", e.what());
    status = 1;
    if (size > 1)
      MPI_Abort(PETSC_COMM_WORLD, status);
  } catch (const wetpack::PetscFailure& e) {
    // PETSc errors may be raised on some ranks only: report here and stop every rank.
    std::fprintf(stderr, "wetpack: PETSc error: %s\n", e.what());
    status = is_input_error(e.code) ? 2 : 1;
    if (size > 1)
      MPI_Abort(PETSC_COMM_WORLD, status);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "wetpack: error: out of memory on rank %d (a smaller sample or more ranks)\n",
                 rank);
    status = 1;
    if (size > 1)
      MPI_Abort(PETSC_COMM_WORLD, status);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wetpack: failure: %s\n", e.what());
    status = 1;
    if (size > 1)
      MPI_Abort(PETSC_COMM_WORLD, status);
  }
  // Every log stage pushed is popped on every path (StageGuard); say so if one was not.
  if (const int stage = wetpack::current_log_stage(); stage > 0 && rank == 0)
    std::fprintf(stderr, "wetpack: internal error: PETSc log stage %d left open\n", stage);
  PetscPopErrorHandler();
  PetscFinalize();
  return status;
}
