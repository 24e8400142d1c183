// Collective pass/fail checks: one reduction for the verdict, one broadcast for the message.
#include "wetpack/core/collective.hpp"

#include <string>

namespace wetpack {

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
  if (first == size)
    return {};
  // Broadcast the failing rank's message so every rank reports the same text.
  int length = static_cast<int>(message.size());
  MPI_Bcast(&length, 1, MPI_INT, first, comm);
  std::string text(static_cast<std::size_t>(length), '\0');
  if (rank == first)
    text = message;
  MPI_Bcast(text.data(), length, MPI_CHAR, first, comm);
  return text.empty() ? std::string("failure on rank ") + std::to_string(first) : text;
}

void require_collective(MPI_Comm comm, bool local_ok, const std::string& message) {
  std::string text = collective_failure(comm, local_ok, message);
  if (!text.empty())
    throw InputError(text);
}

} // namespace wetpack
