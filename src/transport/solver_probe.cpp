// Throw-away solve that reads the flow solver's options early (see the header).
#include "wetpack/transport/solver_probe.hpp"

#include <petscsnes.h>

#include <cstdarg>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/transport/nonlinear_solver.hpp"

namespace wetpack::transport {
namespace {

PetscErrorCode silent_vfprintf(FILE*, const char[], va_list) {
  return 0;
}

/// Silences PETSc's printing (monitors, viewers, -snes_test_jacobian) while alive.
class SilencePetsc {
public:
  SilencePetsc() : saved_(PetscVFPrintf) { PetscVFPrintf = silent_vfprintf; }
  ~SilencePetsc() { PetscVFPrintf = saved_; }
  SilencePetsc(const SilencePetsc&) = delete;
  SilencePetsc& operator=(const SilencePetsc&) = delete;

private:
  PetscErrorCode (*saved_)(FILE*, const char[], va_list);
};

/// F(x) = x − 1: linear, so every solver converges in one step.
PetscErrorCode probe_function(SNES, Vec x, Vec f, void*) {
  PetscCall(VecCopy(x, f));
  PetscCall(VecShift(f, -1.0));
  return 0;
}

/// J = I, assembled once; a matrix-free operator (-snes_mf_operator) is told its new base.
PetscErrorCode probe_jacobian(SNES, Vec, Mat A, Mat P, void*) {
  if (A != P) {
    PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  }
  return 0;
}

/// The objects of the probe, destroyed on every path (the SNES first: it refers to the rest).
struct ProbeObjects {
  VecHandle x, f;
  MatHandle J;
  SnesHandle snes;
};

void run_probe(MPI_Comm comm, const TransportParams& params) {
  ProbeObjects p;
  const PetscInt n = 2;
  WP_PETSC(VecCreateMPI(comm, n, PETSC_DETERMINE, p.x.out()));
  WP_PETSC(VecDuplicate(p.x, p.f.out()));
  WP_PETSC(MatCreateAIJ(comm, n, n, PETSC_DETERMINE, PETSC_DETERMINE, 1, nullptr, 0, nullptr,
                        p.J.out()));
  PetscInt lo = 0, hi = 0;
  WP_PETSC(MatGetOwnershipRange(p.J, &lo, &hi));
  for (PetscInt r = lo; r < hi; ++r)
    WP_PETSC(MatSetValue(p.J, r, r, 1.0, INSERT_VALUES));
  WP_PETSC(MatAssemblyBegin(p.J, MAT_FINAL_ASSEMBLY));
  WP_PETSC(MatAssemblyEnd(p.J, MAT_FINAL_ASSEMBLY));
  WP_PETSC(SNESCreate(comm, p.snes.out()));
  WP_PETSC(SNESSetOptionsPrefix(p.snes, "flow_"));
  WP_PETSC(SNESSetFunction(p.snes, p.f, probe_function, nullptr));
  WP_PETSC(SNESSetJacobian(p.snes, p.J, p.J, probe_jacobian, nullptr));
  if (params.bounds == BoundStrategy::VI)
    WP_PETSC(SNESSetType(p.snes, SNESVINEWTONRSLS));
  SNESLineSearch ls = nullptr;
  WP_PETSC(SNESGetLineSearch(p.snes, &ls));
  WP_PETSC(SNESLineSearchSetType(ls, default_line_search));
  WP_PETSC(SNESSetFromOptions(p.snes));
  WP_PETSC(VecSet(p.x, 0.5));
  WP_PETSC(SNESSolve(p.snes, nullptr, p.x));
}

} // namespace

void probe_flow_solver_options(MPI_Comm comm, const TransportParams& params) {
  std::string problem;
  {
    SilencePetsc quiet;
    try {
      run_probe(comm, params);
    } catch (const PetscFailure& e) {
      problem =
          std::string("the flow solver's PETSc options (-flow_...) are not accepted: ") + e.what();
    }
  }
  if (problem.empty() && params.pc_reuse > 0.0) {
    // The reuse policy sets the lag itself after every Jacobian: PETSc's lag would be ignored.
    PetscBool lag = PETSC_FALSE;
    WP_PETSC(PetscOptionsHasName(nullptr, "flow_", "-snes_lag_preconditioner", &lag));
    if (lag)
      problem = "option -flow_snes_lag_preconditioner: needs -transport_pc_reuse 0 (the "
                "reuse policy of -transport_pc_reuse " +
                format_g(params.pc_reuse) + " decides when the preconditioner is rebuilt)";
  }
  if (problem.empty() && params.pc_matrix == "faces") {
    // Finite-difference Jacobians fill the preconditioning matrix from its own pattern: on the
    // face graph alone they would fold J's other entries into it.
    for (const char* fd : {"-snes_fd_color", "-snes_fd"}) {
      PetscBool set = PETSC_FALSE;
      WP_PETSC(PetscOptionsHasName(nullptr, "flow_", fd, &set));
      if (set && problem.empty())
        problem = std::string("option -flow_") + (fd + 1) +
                  ": needs -transport_pc_matrix full (a finite-difference Jacobian is computed "
                  "into the preconditioning matrix, which -transport_pc_matrix faces restricts "
                  "to the face graph)";
    }
  }
  require_collective(comm, problem.empty(), problem);
}

} // namespace wetpack::transport
