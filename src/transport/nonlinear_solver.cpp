// The flow solver's SNES with exception-safe callbacks (see nonlinear_solver.hpp).
#include "wetpack/transport/nonlinear_solver.hpp"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/grain_ordering.hpp"

namespace wetpack::transport {

void restrict_to_pattern(Mat J, Mat P) {
  // Both are assembled AIJ matrices with the same row layout; P's pattern is read first (rows
  // of an assembled matrix), then every entry of P is overwritten with J's.
  PetscInt lo = 0, hi = 0;
  WP_PETSC(MatGetOwnershipRange(P, &lo, &hi));
  std::vector<std::size_t> ptr(1, 0);
  std::vector<PetscInt> cols;
  for (PetscInt r = lo; r < hi; ++r) {
    PetscInt n = 0;
    const PetscInt* c = nullptr;
    WP_PETSC(MatGetRow(P, r, &n, &c, nullptr));
    cols.insert(cols.end(), c, c + n);
    WP_PETSC(MatRestoreRow(P, r, &n, &c, nullptr));
    ptr.push_back(cols.size());
  }
  std::vector<PetscScalar> vals(cols.size(), 0.0);
  for (PetscInt r = lo; r < hi; ++r) {
    const std::size_t b = ptr[static_cast<std::size_t>(r - lo)],
                      e = ptr[static_cast<std::size_t>(r - lo) + 1];
    PetscInt nj = 0;
    const PetscInt* cj = nullptr;
    const PetscScalar* vj = nullptr;
    WP_PETSC(MatGetRow(J, r, &nj, &cj, &vj));
    std::size_t k = b;
    for (PetscInt q = 0; q < nj; ++q) { // both rows' columns are sorted
      while (k < e && cols[k] < cj[q])
        ++k;
      if (k < e && cols[k] == cj[q])
        vals[k] = vj[q];
    }
    WP_PETSC(MatRestoreRow(J, r, &nj, &cj, &vj));
  }
  for (PetscInt r = lo; r < hi; ++r) {
    const std::size_t b = ptr[static_cast<std::size_t>(r - lo)],
                      e = ptr[static_cast<std::size_t>(r - lo) + 1];
    WP_PETSC(MatSetValues(P, 1, &r, static_cast<PetscInt>(e - b), cols.data() + b, vals.data() + b,
                          INSERT_VALUES));
  }
  WP_PETSC(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  WP_PETSC(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
}

NonlinearSolver::NonlinearSolver(MPI_Comm comm, Vec f, Mat J, Residual residual, Jacobian jacobian,
                                 Setup setup)
    : residual_(std::move(residual)), jacobian_(std::move(jacobian)),
      precheck_(std::move(setup.precheck)), pc_reuse_(setup.pc_reuse), J_(J),
      P_(setup.preconditioning) {
  WP_PETSC(SNESCreate(comm, snes_.out()));
  WP_PETSC(SNESSetOptionsPrefix(snes_, setup.prefix.c_str()));
  WP_PETSC(SNESSetFunction(snes_, f, function_cb, this));
  WP_PETSC(SNESSetJacobian(snes_, J, P_ ? P_ : J, jacobian_cb, this));
  if (setup.vi)
    WP_PETSC(SNESSetType(snes_, SNESVINEWTONRSLS));
  SNESLineSearch ls = nullptr;
  // Options override the default line search (one residual evaluation per Newton iteration).
  WP_PETSC(SNESGetLineSearch(snes_, &ls));
  WP_PETSC(SNESLineSearchSetType(ls, default_line_search));
  if (setup.reproducible) {
    // Defaults that options override: a direct solve of the gathered system on every rank, in
    // grain-id order, so the factors and each solve are the same bits at any rank count.
    register_grain_ordering();
    KSP k = nullptr;
    PC pc = nullptr;
    WP_PETSC(SNESGetKSP(snes_, &k));
    WP_PETSC(KSPSetType(k, KSPPREONLY));
    WP_PETSC(KSPGetPC(k, &pc));
    WP_PETSC(PCSetType(pc, PCREDUNDANT));
    // The inner solver's defaults go into the options database (PCREDUNDANT makes its KSP at
    // set-up), unless the options name another outer preconditioner, which would leave them
    // unused (-options_left would list them).
    char outer[64] = "";
    PetscBool outer_set = PETSC_FALSE;
    WP_PETSC(PetscOptionsGetString(nullptr, setup.prefix.c_str(), "-pc_type", outer, sizeof outer,
                                   &outer_set));
    if (outer_set == PETSC_FALSE || std::string(outer) == PCREDUNDANT)
      for (const auto& [name, value] :
           {std::pair<std::string, std::string>{"redundant_pc_type", "lu"},
            {"redundant_pc_factor_mat_ordering_type", grain_ordering_name}}) {
        const std::string key = "-" + setup.prefix + name;
        PetscBool set = PETSC_FALSE;
        WP_PETSC(PetscOptionsHasName(nullptr, nullptr, key.c_str(), &set));
        if (set == PETSC_FALSE)
          WP_PETSC(PetscOptionsSetValue(nullptr, key.c_str(), value.c_str()));
      }
  }
  WP_PETSC(SNESSetFromOptions(snes_));
  // A direct solve (-flow_ksp_type preonly: one application of the factors) always reports
  // one iteration, so the reuse policy would keep the first factors for the whole step: the
  // chord method instead of Newton. Its factors are rebuilt at every Newton iteration.
  KSP ksp = nullptr;
  PetscBool preonly = PETSC_FALSE;
  WP_PETSC(SNESGetKSP(snes_, &ksp));
  WP_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(ksp), KSPPREONLY, &preonly));
  if (preonly == PETSC_TRUE)
    pc_reuse_ = 0.0;
  PetscBool vi = PETSC_FALSE;
  WP_PETSC(PetscObjectTypeCompareAny(reinterpret_cast<PetscObject>(snes_.get()), &vi,
                                     SNESVINEWTONRSLS, SNESVINEWTONSSLS, ""));
  is_vi_ = vi == PETSC_TRUE;
  if (is_vi_) {
    WP_PETSC(SNESVISetVariableBounds(snes_, setup.lower, setup.upper));
  } else if (precheck_) {
    WP_PETSC(SNESGetLineSearch(snes_, &ls));
    WP_PETSC(SNESLineSearchSetPreCheck(ls, precheck_cb, this));
  }
}

template <class Body>
PetscErrorCode NonlinearSolver::guarded(const char* callback, Body&& body) noexcept {
  try {
    body();
    return 0;
  } catch (...) {
    // The first exception wins; PETSc unwinds with the error code (its own trace lines are
    // of type PETSC_ERROR_REPEAT, which the capture handler ignores).
    if (!pending_) {
      pending_ = std::current_exception();
      pending_callback_ = callback;
    }
    return PETSC_ERR_USER;
  }
}

PetscErrorCode NonlinearSolver::function_cb(SNES, Vec x, Vec f, void* ctx) {
  auto* self = static_cast<NonlinearSolver*>(ctx);
  return self->guarded("residual", [&] { self->residual_(x, f); });
}

PetscErrorCode NonlinearSolver::jacobian_cb(SNES, Vec x, Mat A, Mat P, void* ctx) {
  auto* self = static_cast<NonlinearSolver*>(ctx);
  return self->guarded("Jacobian", [&] {
    // The decision reads the last linear solve only, so it can precede the new Jacobian.
    const bool rebuild = self->pc_reuse_ > 0.0 ? self->decide_pc_reuse() : true;
    if (!self->P_) {
      self->jacobian_(x, A, P);
      return;
    }
    // J is assembled as without the sparser matrix (A is J, or the matrix-free operator).
    self->jacobian_(x, A, self->J_);
    if (rebuild)
      restrict_to_pattern(self->J_, P);
  });
}

bool NonlinearSolver::decide_pc_reuse() {
  // SNESComputeJacobian reads the lag after this callback: -2 rebuilds the preconditioner once
  // (then the lag is -1), -1 keeps it (KSPSetReusePreconditioner). The Krylov iterations and
  // reason are those of the last linear solve (the same on every rank, so is the decision).
  KSP ksp = nullptr;
  WP_PETSC(SNESGetKSP(snes_, &ksp));
  PetscInt last = 0;
  KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
  WP_PETSC(KSPGetIterationNumber(ksp, &last));
  WP_PETSC(KSPGetConvergedReason(ksp, &reason));
  bool rebuild = pc_rebuild_ || reason < 0;
  if (!rebuild && pc_measure_) {
    pc_fresh_its_ = last;
    pc_measure_ = false;
  } else if (!rebuild) {
    rebuild = static_cast<double>(last) >
              pc_reuse_ * static_cast<double>(std::max<PetscInt>(pc_fresh_its_, 1));
  }
  WP_PETSC(SNESSetLagPreconditioner(snes_, rebuild ? -2 : -1));
  if (rebuild) {
    pc_rebuild_ = false;
    pc_measure_ = true;
  }
  return rebuild;
}

PetscErrorCode NonlinearSolver::precheck_cb(SNESLineSearch, Vec x, Vec y, PetscBool* changed,
                                            void* ctx) {
  auto* self = static_cast<NonlinearSolver*>(ctx);
  return self->guarded("line-search pre-check",
                       [&] { *changed = self->precheck_(x, y) ? PETSC_TRUE : PETSC_FALSE; });
}

void NonlinearSolver::rethrow_pending() {
  if (!pending_)
    return;
  const std::exception_ptr e = std::exchange(pending_, nullptr);
  const std::string callback = std::exchange(pending_callback_, "");
  clear_petsc_message();
  std::string what = "unknown exception";
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& x) {
    what = x.what();
  } catch (...) {
  }
  throw SolverCallbackError(callback + " callback of the flow solver: " + what);
}

NonlinearSolver::Outcome NonlinearSolver::solve(Vec x) {
  pending_ = nullptr;
  // Each step builds its own preconditioner at its first Newton iteration: a step then does not
  // depend on the solver's history, so a restarted run or a rebuilt solver (re-tessellation)
  // repeats the uninterrupted run's steps bit for bit.
  pc_rebuild_ = true;
  const PetscErrorCode ierr = SNESSolve(snes_, nullptr, x);
  rethrow_pending();
  if (ierr)
    throw_petsc_failure(ierr, "SNESSolve", __FILE__, __LINE__);
  Outcome out;
  SNESConvergedReason reason;
  WP_PETSC(SNESGetConvergedReason(snes_, &reason));
  PetscInt its = 0, lits = 0;
  WP_PETSC(SNESGetIterationNumber(snes_, &its));
  WP_PETSC(SNESGetLinearSolveIterations(snes_, &lits));
  out.iterations = static_cast<int>(its);
  out.linear_iterations = static_cast<int>(lits);
  out.reason = SNESConvergedReasons[reason];
  out.converged = reason > 0;
  if (reason == SNES_CONVERGED_SNORM_RELATIVE) {
    // PETSc reports a line search that failed with a step shorter than stol·|x| as
    // convergence by step norm, whatever the residual (seen with 0 iterations and |F| = 4.1
    // where the start had 4.1): such a solve has not converged.
    SNESLineSearch ls = nullptr;
    SNESLineSearchReason lsr = SNES_LINESEARCH_SUCCEEDED;
    WP_PETSC(SNESGetLineSearch(snes_, &ls));
    WP_PETSC(SNESLineSearchGetReason(ls, &lsr));
    if (lsr != SNES_LINESEARCH_SUCCEEDED) {
      out.converged = false;
      out.reason = "DIVERGED_LINE_SEARCH";
    }
  }
  return out;
}

void NonlinearSolver::flag_function_domain_error() const {
  WP_PETSC(SNESSetFunctionDomainError(snes_));
}
void NonlinearSolver::flag_jacobian_domain_error() const {
  WP_PETSC(SNESSetJacobianDomainError(snes_));
}

} // namespace wetpack::transport
