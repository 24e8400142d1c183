// The face-graph preconditioning matrix (-transport_pc_matrix faces; run at 1, 2 and 3 ranks):
// - restrict_to_pattern copies J's entries on the face graph exactly and nothing else, while J
//   itself couples neighbours of neighbours (the entries the preconditioner leaves out);
// - preconditioning with it changes the Krylov iterations, not the solution: the same steps
//   land on the same water to the Newton tolerance.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/scoped_options.hpp"
#include "support/slab_lattice.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/nonlinear_solver.hpp"

using namespace wetpack;

namespace {

/// Owned water after `n` fixed steps of `dt`, and the Krylov iterations they took.
std::vector<double> water_after(transport::FlowProblem& flow, const geometry::CellGraph& g, int n,
                                double dt, long& krylov) {
  test::start(flow, g);
  krylov = 0;
  for (int k = 0; k < n; ++k) {
    const auto r = flow.try_step(dt);
    REQUIRE(r.converged);
    krylov += r.ksp_iterations;
    flow.accept();
  }
  const PetscScalar* a = nullptr;
  WP_PETSC(VecGetArrayRead(flow.water(), &a));
  std::vector<double> V(a, a + g.n_owned);
  WP_PETSC(VecRestoreArrayRead(flow.water(), &a));
  return V;
}

} // namespace

TEST_CASE("pc matrix: the face-graph restriction holds J's face entries exactly, no others",
          "[mpi][pc_pattern]") {
  const MPI_Comm comm = PETSC_COMM_WORLD;
  const geometry::Box box = test::lattice_box();
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  const auto g = test::tessellate_lattice(comm, box, 0.0);
  transport::FlowProblem flow(comm, g, wp, tp);
  test::start(flow, *g);
  REQUIRE(flow.try_step(2.0).converged); // sets the step's Δt; J is formed at its trial water
  Mat J = nullptr, P0 = nullptr;
  WP_PETSC(SNESGetJacobian(flow.snes(), &J, &P0, nullptr, nullptr));
  REQUIRE(J == P0); // the default: J preconditions itself
  flow.form_jacobian(flow.water(), J, J);
  MatHandle P = transport::face_graph_matrix(comm, *g);
  WP_PETSC(MatSetValue(P, g->row[0], g->row[0], 12345.0, INSERT_VALUES)); // overwritten below
  WP_PETSC(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  WP_PETSC(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  transport::restrict_to_pattern(J, P);

  long wrong = 0, face_entries = 0, outside = 0;
  double outside_abs = 0.0;
  for (std::size_t i = 0; i < g->n_owned; ++i) {
    const PetscInt r = g->row[i];
    std::vector<PetscInt> faces{r};
    for (int f = g->face_begin[i]; f < g->face_begin[i + 1]; ++f)
      faces.push_back(g->row[g->face_cell[f]]);
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    PetscInt np = 0, nj = 0;
    const PetscInt *cp = nullptr, *cj = nullptr;
    const PetscScalar *vp = nullptr, *vj = nullptr;
    WP_PETSC(MatGetRow(P, r, &np, &cp, &vp));
    std::vector<PetscInt> pc(cp, cp + np);
    std::vector<double> pv(vp, vp + np);
    WP_PETSC(MatRestoreRow(P, r, &np, &cp, &vp));
    wrong += pc != faces ? 1 : 0; // P keeps exactly the face-graph pattern
    face_entries += static_cast<long>(pc.size());
    WP_PETSC(MatGetRow(J, r, &nj, &cj, &vj));
    for (PetscInt q = 0; q < nj; ++q) {
      const auto it = std::lower_bound(pc.begin(), pc.end(), cj[q]);
      if (it != pc.end() && *it == cj[q]) {
        wrong += pv[static_cast<std::size_t>(it - pc.begin())] == vj[q] ? 0 : 1;
      } else {
        ++outside;
        outside_abs += std::abs(vj[q]);
      }
    }
    WP_PETSC(MatRestoreRow(J, r, &nj, &cj, &vj));
  }
  long counts[3] = {wrong, face_entries, outside};
  MPI_Allreduce(MPI_IN_PLACE, counts, 3, MPI_LONG, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, &outside_abs, 1, MPI_DOUBLE, MPI_SUM, comm);
  CHECK(counts[0] == 0);
  CHECK(counts[1] > 0);
  // J couples neighbours of neighbours (G·D): those entries exist and are not all zero.
  CHECK(counts[2] > counts[1]);
  CHECK(outside_abs > 0.0);
}

TEST_CASE("pc matrix: preconditioning on the face graph changes the Krylov path, not the water",
          "[mpi][pc_pattern]") {
  const MPI_Comm comm = PETSC_COMM_WORLD;
  test::ScopedOptions o{{"-flow_snes_rtol", "1e-12"}};
  const geometry::Box box = test::lattice_box();
  water::WaterParams wp;
  transport::TransportParams full, faces;
  full.rho_g = faces.rho_g = 1e-3;
  faces.pc_matrix = "faces";
  const auto g = test::tessellate_lattice(comm, box, 0.0);
  transport::FlowProblem a(comm, g, wp, full), b(comm, g, wp, faces);
  Mat J = nullptr, P = nullptr;
  WP_PETSC(SNESGetJacobian(b.snes(), &J, &P, nullptr, nullptr));
  REQUIRE(J != P);
  long ka = 0, kb = 0;
  const auto Va = water_after(a, *g, 6, 4.0, ka), Vb = water_after(b, *g, 6, 4.0, kb);
  double diff = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < g->n_owned; ++i) {
    diff = std::max(diff, std::abs(Va[i] - Vb[i]));
    scale = std::max(scale, std::abs(Va[i]));
  }
  MPI_Allreduce(MPI_IN_PLACE, &diff, 1, MPI_DOUBLE, MPI_MAX, comm);
  MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_MAX, comm);
  CHECK(diff / scale < 1e-9);
  CHECK(kb > ka); // the weaker preconditioner needs more Krylov iterations
}
