// Error types of every layer (no PETSc, no MPI). A bad input raises InputError; main() turns
// it into one line on rank 0 and exit status 2. PETSc failures (PetscFailure, WP_PETSC) live
// in core/petsc_error.hpp, the collective checks (all_ok, require_collective) in
// core/collective.hpp, so that the water laws and the core utilities build without PETSc.
#pragma once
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

} // namespace wetpack
