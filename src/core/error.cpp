// PETSc error capture: the first message PETSc raises is kept so main() can print one line.
#include "wetpack/core/error.hpp"

#include <mpi.h>

#include <cstring>
#include <string>

namespace wetpack {
namespace {

std::string& first_petsc_message() {
  static std::string message;  // one per process; PETSc errors are process-local events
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

}  // namespace

void install_petsc_error_handler() { PetscPushErrorHandler(capture_handler, nullptr); }

void throw_petsc_failure(PetscErrorCode code, const char* call, const char*, int) {
  std::string message = first_petsc_message();
  if (message.empty()) message = std::string("PETSc call failed: ") + call;
  first_petsc_message().clear();
  throw PetscFailure(code, message);
}

bool all_ok(MPI_Comm comm, bool local_ok) {
  int ok = local_ok ? 1 : 0, global_ok = 0;
  MPI_Allreduce(&ok, &global_ok, 1, MPI_INT, MPI_MIN, comm);
  return global_ok == 1;
}

std::string collective_failure(MPI_Comm comm, bool local_ok, const std::string& message) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int failing = local_ok ? size : rank, first = size;
  MPI_Allreduce(&failing, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == size) return {};
  // Broadcast the failing rank's message so every rank reports the same text.
  int length = static_cast<int>(message.size());
  MPI_Bcast(&length, 1, MPI_INT, first, comm);
  std::string text(static_cast<std::size_t>(length), '\0');
  if (rank == first) text = message;
  MPI_Bcast(text.data(), length, MPI_CHAR, first, comm);
  return text.empty() ? std::string("failure on rank ") + std::to_string(first) : text;
}

void require_collective(MPI_Comm comm, bool local_ok, const std::string& message) {
  std::string text = collective_failure(comm, local_ok, message);
  if (!text.empty()) throw InputError(text);
}

}  // namespace wetpack

namespace wetpack {
PetscLogStage log_stage(const char* name) {
  PetscLogStage stage = -1;
  WP_PETSC(PetscLogStageGetId(name, &stage));
  if (stage < 0) WP_PETSC(PetscLogStageRegister(name, &stage));
  return stage;
}
}  // namespace wetpack
