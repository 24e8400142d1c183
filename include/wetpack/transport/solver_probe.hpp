// Early check of the flow solver's PETSc options (prefix flow_), before any work is done.
//
// PETSc reads most solver options in SNESSetFromOptions, but some only when the solver is
// first used: the preconditioner's set-up (-flow_pc_factor_mat_solver_type, -flow_pc_hypre_*,
// -flow_pc_gamg_*, …), the Jacobian test (-flow_snes_test_jacobian_*) and the viewers at the
// end of a solve (-flow_snes_view, -flow_snes_converged_reason, -flow_ksp_view, …). The probe
// sets up a throw-away SNES on a 2-cells-per-rank linear problem configured as FlowProblem
// configures its own (prefix, line search, VI type), solves it once with PETSc's output
// silenced, and so marks every option the real solver will read as used: a misspelt or
// unknown option is then left over and refused before any file is written. PETSc options read
// later still are only those of PetscFinalize (see late_petsc_option in core/options.hpp).
#pragma once
#include <mpi.h>

#include "wetpack/transport/transport_params.hpp"

namespace wetpack::transport {

/// Runs the probe on every rank of `comm`. A PETSc error while setting up or solving (an
/// unknown -flow_ksp_type, a missing -flow_pc_factor_mat_solver_type package, …) becomes an
/// InputError on every rank naming PETSc's message. Collective.
void probe_flow_solver_options(MPI_Comm comm, const TransportParams& params);

} // namespace wetpack::transport
