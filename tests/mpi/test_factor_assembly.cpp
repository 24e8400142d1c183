// The product-form factors written straight into their value arrays (FactorAssembly; 1, 2, 3
// ranks) are bit for bit those of MatSetValues (FlowOperator::assemble_factors) and J bit for
// bit that of MatMatMult + MatScale + MatAXPY + MatShift (FlowOperator::form_jacobian), at two
// water states in a row (the second overwrites the first), with and without gravity; and the
// direct assembly on every rank (DirectJacobian: the ghost rows of D from their owners) against
// the product form.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "support/flow_helpers.hpp"
#include "support/slab_lattice.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/direct_jacobian.hpp"
#include "wetpack/transport/factor_assembly.hpp"
#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/water_state.hpp"

using namespace wetpack;

namespace {

/// Every owned row of M: its global columns and values, concatenated.
void rows_of(Mat M, std::vector<PetscInt>& cols, std::vector<PetscScalar>& vals) {
  cols.clear();
  vals.clear();
  PetscInt r0 = 0, r1 = 0;
  WP_PETSC(MatGetOwnershipRange(M, &r0, &r1));
  for (PetscInt r = r0; r < r1; ++r) {
    PetscInt n = 0;
    const PetscInt* c = nullptr;
    const PetscScalar* v = nullptr;
    WP_PETSC(MatGetRow(M, r, &n, &c, &v));
    cols.push_back(-1 - r); // row marker
    cols.insert(cols.end(), c, c + n);
    vals.insert(vals.end(), v, v + n);
    WP_PETSC(MatRestoreRow(M, r, &n, &c, &v));
  }
}

/// J of two problems on the same graph at one state: both started alike, a converged trial
/// step of Δt = 2 rejected (it sets the step's Δt), then each one's SNES matrix formed at a's
/// trial water.
std::pair<Mat, Mat> jacobians_at_one_state(transport::FlowProblem& a, transport::FlowProblem& b,
                                           const geometry::CellGraph& g) {
  test::start(a, g);
  test::start(b, g);
  REQUIRE(a.try_step(2.0).converged);
  a.reject();
  REQUIRE(b.try_step(2.0).converged);
  b.reject();
  Mat Ja = nullptr, Jb = nullptr;
  WP_PETSC(SNESGetJacobian(a.snes(), &Ja, nullptr, nullptr, nullptr));
  WP_PETSC(SNESGetJacobian(b.snes(), &Jb, nullptr, nullptr, nullptr));
  a.form_jacobian(a.water(), Ja, Ja);
  b.form_jacobian(a.water(), Jb, Jb);
  return {Ja, Jb};
}

/// The largest relative difference of the owned water after three accepted steps of Δt = 2 of
/// each problem (over all ranks).
double water_difference_after_steps(transport::FlowProblem& a, transport::FlowProblem& b,
                                    MPI_Comm comm) {
  for (int k = 0; k < 3; ++k) {
    const auto ra = a.try_step(2.0), rb = b.try_step(2.0);
    REQUIRE(ra.converged);
    REQUIRE(rb.converged);
    a.accept();
    b.accept();
  }
  const auto Va = test::owned_water(a), Vb = test::owned_water(b);
  double worst = 0.0;
  for (std::size_t i = 0; i < Va.size(); ++i)
    worst = std::max(worst, std::abs(Vb[i] - Va[i]) / Va[i]);
  MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, comm);
  return worst;
}

bool same_bits(Mat A, Mat B) {
  std::vector<PetscInt> ca, cb;
  std::vector<PetscScalar> va, vb;
  rows_of(A, ca, va);
  rows_of(B, cb, vb);
  return ca == cb && va.size() == vb.size() &&
         (va.empty() || std::memcmp(va.data(), vb.data(), va.size() * sizeof(PetscScalar)) == 0);
}

/// Compares M with the reference R row by row: the same columns, and the largest difference
/// of a value relative to its row's largest magnitude; `bitwise` counts values that differ in
/// any bit. Collective (the results are reduced over the ranks).
struct RowComparison {
  long column_mismatches = 0, differing_values = 0;
  double worst = 0.0;
};

RowComparison compare_rows(Mat R, Mat M, MPI_Comm comm) {
  RowComparison out;
  PetscInt r0 = 0, r1 = 0;
  WP_PETSC(MatGetOwnershipRange(R, &r0, &r1));
  for (PetscInt r = r0; r < r1; ++r) {
    PetscInt nr = 0, nm = 0;
    const PetscInt *cr = nullptr, *cm = nullptr;
    const PetscScalar *vr = nullptr, *vm = nullptr;
    WP_PETSC(MatGetRow(R, r, &nr, &cr, &vr));
    WP_PETSC(MatGetRow(M, r, &nm, &cm, &vm));
    if (nr != nm || !std::equal(cr, cr + nr, cm)) {
      ++out.column_mismatches;
    } else {
      double scale = 0.0;
      for (PetscInt k = 0; k < nr; ++k)
        scale = std::max(scale, std::abs(vr[k]));
      for (PetscInt k = 0; k < nr; ++k) {
        out.differing_values += std::memcmp(&vr[k], &vm[k], sizeof(PetscScalar)) != 0 ? 1 : 0;
        out.worst = std::max(out.worst, std::abs(vr[k] - vm[k]) / scale);
      }
    }
    WP_PETSC(MatRestoreRow(M, r, &nm, &cm, &vm));
    WP_PETSC(MatRestoreRow(R, r, &nr, &cr, &vr));
  }
  long counts[2] = {out.column_mismatches, out.differing_values};
  MPI_Allreduce(MPI_IN_PLACE, counts, 2, MPI_LONG, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, &out.worst, 1, MPI_DOUBLE, MPI_MAX, comm);
  out.column_mismatches = counts[0];
  out.differing_values = counts[1];
  return out;
}

int comm_size(MPI_Comm comm) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  return size;
}

} // namespace

TEST_CASE("factor assembly: G, D, H and J bit for bit those of MatSetValues and MatAXPY; the "
          "direct assembly's J theirs to rounding across ranks",
          "[mpi][factor_assembly]") {
  // The direct assembly (DirectJacobian): the ghost cells' rows of D come from their owners
  // through a star forest; J has the product's pattern and its values to rounding (several
  // ranks sum G_ij D_jk in another order than MatMatMult's MPIAIJ product), bit for bit on one.
  const MPI_Comm comm = PETSC_COMM_WORLD;
  const geometry::Box box = test::lattice_box();
  for (const double rho_g : {0.0, 1e-3}) {
    water::WaterParams wp;
    transport::TransportParams tp;
    tp.rho_g = rho_g;
    const auto g = test::tessellate_lattice(comm, box, 0.1);
    transport::FlowOperator op(comm, *g, wp, tp);
    transport::Loading L;
    L.mode = transport::Loading::Mode::FixedFlux;
    op.set_loading(L);
    transport::WaterState st(comm, *g, wp);
    transport::JacobianFactors f_ref(comm, *g), f_new(comm, *g);
    MatHandle J_ref, J_new;
    WP_PETSC(MatMatMult(f_ref.G, f_ref.D, MAT_INITIAL_MATRIX, PETSC_DEFAULT, J_ref.out()));
    WP_PETSC(MatMatMult(f_new.G, f_new.D, MAT_INITIAL_MATRIX, PETSC_DEFAULT, J_new.out()));
    transport::FactorAssembly fast(op, f_new, J_new);
    long ghosts = static_cast<long>(g->n_local() - g->n_owned);
    MPI_Allreduce(MPI_IN_PLACE, &ghosts, 1, MPI_LONG, MPI_SUM, comm);
    CHECK((comm_size(comm) == 1 ? ghosts == 0 : ghosts > 0));
    transport::DirectJacobian direct(comm, *g);
    MatHandle J = direct.matrix();
    direct.locate(J);
    KspHandle ksp;
    WP_PETSC(KSPCreate(comm, ksp.out()));
    WP_PETSC(KSPSetType(ksp, KSPPREONLY));
    PC pc = nullptr;
    WP_PETSC(KSPGetPC(ksp, &pc));
    WP_PETSC(PCSetType(pc, PCJACOBI));
    VecHandle b, x, d;
    WP_PETSC(MatCreateVecs(J, x.out(), b.out()));
    WP_PETSC(VecDuplicate(b, d.out()));
    WP_PETSC(VecSet(b, 1.0));
    transport::NonfiniteRecord record;
    for (unsigned seed : {5u, 6u}) {
      INFO("rho_g " << rho_g << ", water seed " << seed << ", ranks " << comm_size(comm));
      st.set_water(test::random_saturation_water(*g, 0.2, 0.95, seed), true);
      transport::FlowEval e;
      op.evaluate(st.base(), st.water_local(), e);
      const double dt = 3.0;
      op.assemble_factors(st.bridges(), e, f_ref, record);
      transport::FlowOperator::form_jacobian(f_ref, dt, J_ref);
      fast.assemble(st.bridges(), e, dt, f_new, J_new, record);
      CHECK(same_bits(f_ref.G, f_new.G));
      CHECK(same_bits(f_ref.D, f_new.D));
      CHECK(same_bits(f_ref.H, f_new.H));
      CHECK(same_bits(J_ref, J_new));
      // Not trivially equal: J couples neighbours of neighbours and has nonzero values.
      PetscReal norm = 0.0;
      WP_PETSC(MatNorm(J_new, NORM_FROBENIUS, &norm));
      CHECK(norm > 1.0);
      direct.assemble(op, st.bridges(), e, dt, J, record);
      const RowComparison c = compare_rows(J_ref, J, comm);
      CHECK(c.column_mismatches == 0);
      CHECK(c.worst < 1e-14);
      if (comm_size(comm) == 1)
        CHECK(c.differing_values == 0);
      // A preconditioner set up on the first values sees the second (J's state is marked):
      // Jacobi's x = b / diag(J) at the values of this seed.
      WP_PETSC(KSPSetOperators(ksp, J, J));
      WP_PETSC(KSPSolve(ksp, b, x));
      WP_PETSC(MatGetDiagonal(J, d));
      WP_PETSC(VecPointwiseDivide(d, b, d));
      WP_PETSC(VecAXPY(d, -1.0, x));
      PetscReal stale = 0.0;
      WP_PETSC(VecNorm(d, NORM_INFINITY, &stale));
      CHECK(stale == 0.0);
    }
  }
}

TEST_CASE("factor assembly: the formable pattern leaves out only J's zeros on every rank",
          "[mpi][factor_assembly]") {
  // The product form on the faces a bridge can reach (-transport_jacobian_pattern formable):
  // J holds J's entries of the full pattern bit for bit, what it leaves out is 0, and the same
  // steps land on the same water to the Newton tolerance.
  const MPI_Comm comm = PETSC_COMM_WORLD;
  const geometry::Box box = test::lattice_box();
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  tp.jacobian = "product";
  transport::TransportParams tp_all = tp, tp_formable = tp;
  tp_all.jacobian_pattern = "all";
  tp_formable.jacobian_pattern = "formable";
  const auto g = test::tessellate_lattice(comm, box, 0.1);
  transport::FlowProblem all(comm, g, wp, tp_all), formable(comm, g, wp, tp_formable);
  // J of both at the same state: the same committed state (no step accepted yet), at its water.
  const auto [Ja, Jf] = jacobians_at_one_state(all, formable, *g);
  long counts[4] = {0, 0, 0, 0}; // wrong, kept, dropped, dropped nonzero
  PetscInt r0 = 0, r1 = 0;
  WP_PETSC(MatGetOwnershipRange(Ja, &r0, &r1));
  for (PetscInt r = r0; r < r1; ++r) {
    PetscInt na = 0, nf = 0;
    const PetscInt *ca = nullptr, *cf = nullptr;
    const PetscScalar *va = nullptr, *vf = nullptr;
    WP_PETSC(MatGetRow(Ja, r, &na, &ca, &va));
    WP_PETSC(MatGetRow(Jf, r, &nf, &cf, &vf));
    PetscInt k = 0;
    for (PetscInt q = 0; q < na; ++q) {
      if (k < nf && cf[k] == ca[q]) {
        counts[0] += va[q] == vf[k] ? 0 : 1;
        ++counts[1];
        ++k;
      } else {
        ++counts[2];
        counts[3] += va[q] != 0.0 ? 1 : 0;
      }
    }
    counts[0] += k == nf ? 0 : 1;
    WP_PETSC(MatRestoreRow(Jf, r, &nf, &cf, &vf));
    WP_PETSC(MatRestoreRow(Ja, r, &na, &ca, &va));
  }
  MPI_Allreduce(MPI_IN_PLACE, counts, 4, MPI_LONG, MPI_SUM, comm);
  CHECK(counts[0] == 0);
  CHECK(counts[3] == 0);
  CHECK(counts[2] > counts[1] / 10); // a real reduction
  CHECK(water_difference_after_steps(all, formable, comm) < 1e-9);
}

TEST_CASE("direct assembly on every rank: the formable pattern and the steps of the product form",
          "[mpi][factor_assembly]") {
  // Through FlowProblem, with J's formable pattern (the ghost rows of D on their owners' kept
  // faces): the same pattern as the product form's, its values to rounding, and three steps to
  // the same water within the Newton tolerance.
  const MPI_Comm comm = PETSC_COMM_WORLD;
  const geometry::Box box = test::lattice_box();
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  tp.jacobian_pattern = "formable";
  transport::TransportParams tp_product = tp, tp_direct = tp;
  tp_product.jacobian = "product";
  tp_direct.jacobian = "direct";
  const auto g = test::tessellate_lattice(comm, box, 0.1);
  transport::FlowProblem product(comm, g, wp, tp_product), direct(comm, g, wp, tp_direct);
  REQUIRE_FALSE(product.direct_jacobian());
  REQUIRE(direct.direct_jacobian());
  const auto [Jp, Jd] = jacobians_at_one_state(product, direct, *g);
  const RowComparison c = compare_rows(Jp, Jd, comm);
  CHECK(c.column_mismatches == 0);
  CHECK(c.worst < 1e-14);
  // A real reduction: fewer entries than J on every face (the same assembly, no faces left out).
  const auto nonzeros = [](Mat M) {
    MatInfo info;
    WP_PETSC(MatGetInfo(M, MAT_GLOBAL_SUM, &info));
    return info.nz_used;
  };
  const MatHandle J_all = transport::DirectJacobian(comm, *g).matrix();
  CHECK(nonzeros(Jd) < 0.95 * nonzeros(J_all));
  CHECK(water_difference_after_steps(product, direct, comm) < 1e-9);
}
