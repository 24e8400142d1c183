// Collective pass/fail checks: every rank learns whether any rank failed, and the message
// of the lowest failing rank, so that all ranks throw the same error and rank 0 prints it.
#pragma once
#include <mpi.h>

#include <string>

#include "wetpack/core/error.hpp"

namespace wetpack {

/// True when every rank passes `local_ok`; collective on `comm`.
bool all_ok(MPI_Comm comm, bool local_ok);

/// Throws InputError(message) on every rank when any rank has `local_ok == false`.
/// The message of the lowest failing rank is used, so the line printed by rank 0 names it.
void require_collective(MPI_Comm comm, bool local_ok, const std::string& message);

/// The message of the lowest rank with `local_ok == false`, on every rank, or "" when every
/// rank passes; collective on `comm`. For failures that are not input errors (RunError).
std::string collective_failure(MPI_Comm comm, bool local_ok, const std::string& message);

} // namespace wetpack
