// The LU ordering of -transport_reproducible's redundant direct solve ("wetpack_grain", a
// PETSc MatOrdering): the gathered matrix's rows taken in grain-id order, then nested
// dissection on the matrix in that order. The global rows are numbered rank by rank, so the
// gathered matrix is the same matrix in a different row order at each rank count; in grain-id
// order it is the same matrix bit for bit, and so are its factors and every solve with them.
#pragma once
#include <mpi.h>

#include "wetpack/geometry/cell_graph.hpp"

namespace wetpack::transport {

/// The ordering's name, for -<prefix>pc_factor_mat_ordering_type.
inline constexpr const char* grain_ordering_name = "wetpack_grain";

/// Registers the ordering with PETSc (once per process; later calls do nothing).
void register_grain_ordering();

/// Records the grain id of every global row of `graph` on every rank (an all-gather of the
/// row numbering: 8 bytes per cell on each rank). Collective. The ordering refuses a matrix
/// whose size is not the recorded row count.
void set_grain_ordering_rows(MPI_Comm comm, const geometry::CellGraph& graph);

} // namespace wetpack::transport
