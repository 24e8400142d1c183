// PETSc error capture: the first message PETSc raises is kept so main() can print one line;
// log stages registered by name.
#include "wetpack/core/petsc_error.hpp"

#include <string>

namespace wetpack {
namespace {

std::string& first_petsc_message() {
  static std::string message; // one per process; PETSc errors are process-local events
  return message;
}

PetscErrorCode capture_handler(MPI_Comm, int, const char* func, const char*, PetscErrorCode n,
                               PetscErrorType p, const char* mess, void*) {
  if (p == PETSC_ERROR_INITIAL) {
    std::string text = mess ? mess : "";
    if (text.empty()) {
      const char* generic = nullptr;
      PetscErrorMessage(n, &generic, nullptr);
      text = generic ? generic : "unknown PETSc error";
    }
    first_petsc_message() = text + " (in " + (func ? func : "?") + ")";
  }
  return n;
}

} // namespace

void install_petsc_error_handler() {
  PetscPushErrorHandler(capture_handler, nullptr);
}

void throw_petsc_failure(PetscErrorCode code, const char* call, const char*, int) {
  std::string message = first_petsc_message();
  if (message.empty())
    message = std::string("PETSc call failed: ") + call;
  first_petsc_message().clear();
  throw PetscFailure(code, message);
}

PetscLogStage log_stage(const char* name) {
  PetscLogStage stage = -1;
  WP_PETSC(PetscLogStageGetId(name, &stage));
  if (stage < 0)
    WP_PETSC(PetscLogStageRegister(name, &stage));
  return stage;
}

void set_mpi_errors_fatal() {
  MPI_Comm_set_errhandler(PETSC_COMM_WORLD, MPI_ERRORS_ARE_FATAL);
  MPI_Comm_set_errhandler(PETSC_COMM_SELF, MPI_ERRORS_ARE_FATAL);
}

int current_log_stage() {
  PetscStageLog log = nullptr;
  int stage = -1;
  if (PetscLogGetStageLog(&log) != 0 || !log)
    return -1;
  if (PetscStageLogGetCurrent(log, &stage) != 0)
    return -1;
  return stage;
}

void clear_petsc_message() {
  first_petsc_message().clear();
}

} // namespace wetpack
