// The nonlinear solver of the water transport: owns the SNES (prefix "flow_") and calls the
// residual, Jacobian and line-search pre-check given to it as std::function members (in the
// manner of deal.II's PETScWrappers::NonlinearSolver). No C++ exception crosses PETSc: each
// callback catches everything, stores it, and returns a PETSc error code; solve() rethrows it
// after SNESSolve as a SolverCallbackError naming the callback.
//
// MPI: a callback that throws on some ranks only leaves the others inside SNESSolve's next
// collective, so a SolverCallbackError is rank-local; main() reports it in one line and, with
// more than one rank, aborts the job (README "Architecture", error policy).
#pragma once
#include <petscsnes.h>

#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

#include "wetpack/core/petsc_handle.hpp"

namespace wetpack::transport {

/// The flow solver's line search unless -flow_snes_linesearch_type says otherwise: backtracking
/// (with the Newton predictor it needs about as many iterations as the critical-point search
/// and one residual evaluation per iteration instead of about two; README "A cheap step").
inline constexpr const char* default_line_search = SNESLINESEARCHBT;

/// Overwrites every entry of the assembled AIJ matrix P with J's entry at the same place (0
/// where J has none); J's entries outside P's pattern are left out. The same row layout.
/// Collective (assembles P).
void restrict_to_pattern(Mat J, Mat P);

/// An exception thrown inside a solver callback, rethrown after SNESSolve. what(): "<callback>
/// callback of the flow solver: <the original message>".
struct SolverCallbackError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class NonlinearSolver {
public:
  using Residual = std::function<void(Vec x, Vec f)>;
  using Jacobian = std::function<void(Vec x, Mat A, Mat P)>;
  /// Truncates the Newton update y at x in place; returns whether it changed y.
  using PreCheck = std::function<bool(Vec x, Vec y)>;

  struct Setup {
    std::string prefix = "flow_";
    bool vi = false; ///< start as SNESVINEWTONRSLS (options may still change it)
    Vec lower = nullptr,
        upper = nullptr; ///< VI bounds (used when the final type is a VI); not owned
    PreCheck precheck;   ///< line-search pre-check (used when it is not)
    /// Preconditioner reuse (>= 1; 0: off, PETSc's -flow_snes_lag_preconditioner decides): the
    /// preconditioner is built at the first Newton iteration of each solve and kept across its
    /// later iterations until the last linear solve needed more than this many times the
    /// Krylov iterations of the first solve after the last rebuild, or failed.
    double pc_reuse = 0.0;
    /// A matrix on a sparser pattern than J, within J's (nullptr: J preconditions itself).
    /// The preconditioner is then built on J's entries within that pattern (the others left
    /// out), copied from J whenever the preconditioner is rebuilt. Not owned.
    Mat preconditioning = nullptr;
    /// The linear solve rank-count independent (TransportParams::reproducible): preonly,
    /// PCREDUNDANT, its LU in the grain-id ordering (set_grain_ordering_rows first), unless
    /// options say otherwise.
    bool reproducible = false;
  };

  /// Builds the SNES on `f` (residual layout) and `J` (the Jacobian and preconditioning
  /// matrix) and reads its options. Not owned: f, J (they outlive the solver).
  NonlinearSolver(MPI_Comm comm, Vec f, Mat J, Residual residual, Jacobian jacobian, Setup setup);
  NonlinearSolver(const NonlinearSolver&) = delete;
  NonlinearSolver& operator=(const NonlinearSolver&) = delete;

  struct Outcome {
    bool converged = false;
    int iterations = 0, linear_iterations = 0;
    std::string reason; ///< SNESConvergedReasons' name
  };
  /// Solves from the guess in x (overwritten). Throws SolverCallbackError when a callback threw
  /// and PetscFailure when PETSc failed otherwise.
  Outcome solve(Vec x);

  /// Marks the residual being evaluated as out of the domain (inside a residual callback).
  void flag_function_domain_error() const;
  /// Marks the Jacobian being evaluated as out of the domain (inside a Jacobian callback).
  void flag_jacobian_domain_error() const;

  /// The final solver type is a variational-inequality one (bounds instead of a pre-check).
  bool is_vi() const { return is_vi_; }
  SNES snes() const { return snes_; }

private:
  static PetscErrorCode function_cb(SNES, Vec x, Vec f, void* ctx);
  static PetscErrorCode jacobian_cb(SNES, Vec x, Mat A, Mat P, void* ctx);
  static PetscErrorCode precheck_cb(SNESLineSearch, Vec x, Vec y, PetscBool* changed, void* ctx);
  /// Runs `body`, storing any exception under the callback's name; a PETSc error code out.
  template <class Body> PetscErrorCode guarded(const char* callback, Body&& body) noexcept;
  /// Rethrows the stored exception, if any, as a SolverCallbackError.
  void rethrow_pending();
  /// Before the Jacobian: whether the preconditioner is rebuilt with it (see Setup::pc_reuse;
  /// sets SNES's lag accordingly).
  bool decide_pc_reuse();

  Residual residual_;
  Jacobian jacobian_;
  PreCheck precheck_;
  std::exception_ptr pending_; ///< the first exception of a callback since the last solve
  std::string pending_callback_;
  bool is_vi_ = false;
  double pc_reuse_ = 0.0;
  Mat J_ = nullptr;           ///< the Jacobian (not owned)
  Mat P_ = nullptr;           ///< the sparser preconditioning matrix, or nullptr (not owned)
  bool pc_rebuild_ = true;    ///< the next Jacobian rebuilds the preconditioner
  bool pc_measure_ = false;   ///< the next Jacobian records the fresh preconditioner's iterations
  PetscInt pc_fresh_its_ = 0; ///< Krylov iterations of the first solve after the last rebuild
  SnesHandle snes_;
};

} // namespace wetpack::transport
