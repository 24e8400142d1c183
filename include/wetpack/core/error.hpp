// Error types and the PETSc bridge. A bad input raises InputError; main() turns it into one
// line on rank 0 and exit status 2. A failing PETSc call raises PetscFailure with PETSc's
// own message (captured by the error handler installed in main), never a traceback.
#pragma once
#include <petscsys.h>

#include <stdexcept>
#include <string>

namespace wetpack {

/// A user mistake: bad option value, unreadable or malformed file. Exit status 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A numerical or run-time failure that is not the user's input (exit status 1).
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Writing an output file failed (a full disk, an I/O error); the message names the file and
/// errno's text. A RunError (exit status 1); a caller should not try to write more output
/// after it (a "failure" snapshot would fail the same way and hide the first file's name).
struct OutputError : RunError {
  using RunError::RunError;
};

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

/// True when every rank passes `local_ok`; collective on `comm`.
bool all_ok(MPI_Comm comm, bool local_ok);

/// Throws InputError(message) on every rank when any rank has `local_ok == false`.
/// The message of the lowest failing rank is used, so the line printed by rank 0 names it.
void require_collective(MPI_Comm comm, bool local_ok, const std::string& message);

/// The message of the lowest rank with `local_ok == false`, on every rank, or "" when every
/// rank passes; collective on `comm`. For failures that are not input errors (RunError).
std::string collective_failure(MPI_Comm comm, bool local_ok, const std::string& message);

}  // namespace wetpack

/// Call a PETSc function from C++ code; a non-zero code becomes a PetscFailure exception.
#define WP_PETSC(call)                                                        \
  do {                                                                        \
    PetscErrorCode wp_ierr_ = (call);                                         \
    if (wp_ierr_) ::wetpack::throw_petsc_failure(wp_ierr_, #call, __FILE__, __LINE__); \
  } while (0)

namespace wetpack {
/// The PETSc log stage called `name`, registered on first use (stages are global to PETSc,
/// so objects built several times share one stage).
PetscLogStage log_stage(const char* name);
}  // namespace wetpack
