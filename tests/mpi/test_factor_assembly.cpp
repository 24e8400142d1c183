// The product-form factors written straight into their value arrays (FactorAssembly; 1, 2, 3
// ranks) are bit for bit those of MatSetValues (FlowOperator::assemble_factors) and J bit for
// bit that of MatMatMult + MatScale + MatAXPY + MatShift (FlowOperator::form_jacobian), at two
// water states in a row (the second overwrites the first), with and without gravity.
#include <catch2/catch.hpp>

#include <cstring>
#include <vector>

#include "support/flow_helpers.hpp"
#include "support/slab_lattice.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/factor_assembly.hpp"
#include "wetpack/transport/flow_operator.hpp"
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

bool same_bits(Mat A, Mat B) {
  std::vector<PetscInt> ca, cb;
  std::vector<PetscScalar> va, vb;
  rows_of(A, ca, va);
  rows_of(B, cb, vb);
  return ca == cb && va.size() == vb.size() &&
         (va.empty() || std::memcmp(va.data(), vb.data(), va.size() * sizeof(PetscScalar)) == 0);
}

} // namespace

TEST_CASE("factor assembly: G, D, H and J bit for bit those of MatSetValues and MatAXPY",
          "[mpi][factor_assembly]") {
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
    transport::NonfiniteRecord record;
    for (unsigned seed : {5u, 6u}) {
      INFO("rho_g " << rho_g << ", water seed " << seed);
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
    }
  }
}
