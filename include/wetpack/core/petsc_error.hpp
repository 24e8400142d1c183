// The PETSc bridge: a failing PETSc call raises PetscFailure with PETSc's own message
// (captured by the error handler installed in main), never a traceback; log stages by name.
#pragma once
#include <petscsys.h>

#include <stdexcept>
#include <string>

#include "wetpack/core/error.hpp"

namespace wetpack {

/// A PETSc call returned an error; `code` is PETSc's error code.
struct PetscFailure : std::runtime_error {
  PetscFailure(PetscErrorCode code, const std::string& what)
      : std::runtime_error(what), code(code) {}
  PetscErrorCode code;
};

/// Throws PetscFailure carrying the message PETSc reported for `code`.
[[noreturn]] void throw_petsc_failure(PetscErrorCode code, const char* call, const char* file,
                                      int line);

/// Installs the error handler that records PETSc's first message instead of printing a trace.
void install_petsc_error_handler();

/// The PETSc log stage called `name`, registered on first use (stages are global to PETSc,
/// so objects built several times share one stage).
PetscLogStage log_stage(const char* name);

/// The MPI error policy: MPI failures abort. PETSc 3.18 leaves MPI_ERRORS_RETURN on
/// PETSC_COMM_WORLD, so an unchecked failed MPI call would go unnoticed; this sets
/// MPI_ERRORS_ARE_FATAL on PETSC_COMM_WORLD and PETSC_COMM_SELF (communicators PETSc duplicates
/// from them later inherit it). Call right after PetscInitialize.
void set_mpi_errors_fatal();

/// The log stage now on top of PETSc's stage stack (0: the main stage, nothing pushed; −1:
/// logging is off). Every push has its pop when this is 0 again (checked before PetscFinalize).
int current_log_stage();

/// Forgets the PETSc message captured for a failure that was handled otherwise (a callback's
/// error code after its exception was stored), so it is not reported with a later failure.
void clear_petsc_message();

} // namespace wetpack

/// Call a PETSc function from C++ code; a non-zero code becomes a PetscFailure exception.
#define WP_PETSC(call)                                                                             \
  do {                                                                                             \
    PetscErrorCode wp_ierr_ = (call);                                                              \
    if (wp_ierr_)                                                                                  \
      ::wetpack::throw_petsc_failure(wp_ierr_, #call, __FILE__, __LINE__);                         \
  } while (0)
