// The flow solver's SNES wrapper (issue 9 item 5): no C++ exception crosses a PETSc callback.
// An exception thrown in the residual, the Jacobian or the line-search pre-check is caught in
// the callback, SNESSolve returns, and solve() rethrows it as one SolverCallbackError naming the
// callback and carrying the original message; log stages pushed inside the callback (StageGuard)
// are popped on the way out, and the solver works again afterwards. Reference: F(x) = x − 1.
#include <catch2/catch.hpp>
#include <petscsnes.h>

#include <stdexcept>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/transport/nonlinear_solver.hpp"

using namespace wetpack;
using transport::NonlinearSolver;
using transport::SolverCallbackError;

namespace {

struct LinearProblem {
  VecHandle x, f;
  MatHandle J;
  LinearProblem() {
    WP_PETSC(VecCreateSeq(PETSC_COMM_SELF, 3, x.out()));
    f = duplicate(x);
    WP_PETSC(MatCreateSeqAIJ(PETSC_COMM_SELF, 3, 3, 1, nullptr, J.out()));
    for (PetscInt r = 0; r < 3; ++r)
      WP_PETSC(MatSetValue(J, r, r, 1.0, INSERT_VALUES));
    WP_PETSC(MatAssemblyBegin(J, MAT_FINAL_ASSEMBLY));
    WP_PETSC(MatAssemblyEnd(J, MAT_FINAL_ASSEMBLY));
  }
};

enum class Throw { None, Residual, Jacobian, PreCheck };

} // namespace

TEST_CASE(
    "NonlinearSolver: an exception in a callback comes out of solve() once, stages balanced") {
  LinearProblem p;
  Throw where = Throw::None;
  const PetscLogStage inner = log_stage("TestCallbackStage");
  NonlinearSolver::Setup setup;
  setup.prefix = "test_cb_";
  setup.precheck = [&](Vec, Vec) {
    if (where == Throw::PreCheck)
      throw std::runtime_error("boom in the pre-check");
    return false;
  };
  NonlinearSolver solver(
      PETSC_COMM_SELF, p.f, p.J,
      [&](Vec x, Vec f) {
        StageGuard stage(inner);
        if (where == Throw::Residual)
          throw RunError("boom in the residual");
        WP_PETSC(VecCopy(x, f));
        WP_PETSC(VecShift(f, -1.0));
      },
      [&](Vec, Mat, Mat) {
        StageGuard stage(inner);
        if (where == Throw::Jacobian)
          throw PetscFailure(PETSC_ERR_LIB, "boom in the Jacobian");
      },
      setup);
  const int stage_before = current_log_stage();
  REQUIRE(stage_before >= 0); // logging is on: the balance checks below mean something
  auto solve_from_zero = [&] {
    WP_PETSC(VecSet(p.x, 0.0));
    return solver.solve(p.x);
  };
  for (const auto& [kind, text] :
       {std::pair{Throw::Residual, "residual callback of the flow solver: boom in the residual"},
        std::pair{Throw::Jacobian, "Jacobian callback of the flow solver: boom in the Jacobian"},
        std::pair{Throw::PreCheck,
                  "line-search pre-check callback of the flow solver: boom in the pre-check"}}) {
    where = kind;
    CHECK_THROWS_MATCHES(solve_from_zero(), SolverCallbackError, Catch::Matchers::Message(text));
    CHECK(current_log_stage() == stage_before);
  }
  // The solver is usable again: Newton solves the linear problem in one step.
  where = Throw::None;
  const auto out = solve_from_zero();
  CHECK(out.converged);
  PetscReal xmin = 0.0;
  WP_PETSC(VecMin(p.x, nullptr, &xmin));
  CHECK(xmin == Approx(1.0));
  CHECK(current_log_stage() == stage_before);
}

TEST_CASE("PetscHandle: move-only ownership, destroyed once") {
  VecHandle a;
  WP_PETSC(VecCreateSeq(PETSC_COMM_SELF, 2, a.out()));
  Vec raw = a;
  VecHandle b = std::move(a);
  CHECK(!a);
  CHECK(b.get() == raw);
  a = std::move(b);
  CHECK(a.get() == raw);
  a.reset();
  CHECK(!a);
}
