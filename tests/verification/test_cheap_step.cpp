// The cheap hydraulic step changes no number (issue 10, item 5): the directly assembled
// Jacobian is bit for bit the product form's, and the evaluations a step reuses (the residual's
// in the Jacobian, the solver's last in the trial, the trial's as the committed state's) are
// bit for bit fresh ones.
#include <catch2/catch.hpp>

#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "support/flow_helpers.hpp"
#include "support/test_graphs.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/transport/flow_problem.hpp"

using namespace wetpack;
using transport::FlowProblem;

namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Every entry of two matrices with the same pattern, compared bit for bit.
std::size_t differing_entries(Mat A, Mat B) {
  PetscInt n = 0;
  MatGetLocalSize(A, &n, nullptr);
  std::size_t bad = 0;
  for (PetscInt r = 0; r < n; ++r) {
    PetscInt na = 0, nb = 0;
    const PetscInt *ca = nullptr, *cb = nullptr;
    const PetscScalar *va = nullptr, *vb = nullptr;
    MatGetRow(A, r, &na, &ca, &va);
    MatGetRow(B, r, &nb, &cb, &vb);
    if (na != nb)
      ++bad;
    else
      for (PetscInt k = 0; k < na; ++k)
        if (ca[k] != cb[k] || !same_bits(va[k], vb[k]))
          ++bad;
    MatRestoreRow(B, r, &nb, &cb, &vb);
    MatRestoreRow(A, r, &na, &ca, &va);
  }
  return bad;
}

transport::Loading loading_of(const std::string& name) {
  transport::Loading L;
  if (name == "fixed_flux") {
    L.mode = transport::Loading::Mode::FixedFlux;
  } else if (name == "reservoir") {
    L.mode = transport::Loading::Mode::Reservoir;
    L.psi_reservoir = 0.05;
  } else if (name == "homogeneous") {
    L.mode = transport::Loading::Mode::Homogeneous;
    L.rate = 1e-3;
    L.phase = transport::Phase::Drainage;
  }
  return L;
}

/// Two problems stepped side by side from the same water under homogeneous drainage (rate
/// 0.002; implicit Δt 1 for 20 steps, explicit Δt 0.05 for 400); `between` runs on the second
/// after every accepted step. `bad` counts the values of the committed states (sample numbers,
/// cell fields, every face's bridge) that differ in any bit.
struct PairRun {
  std::size_t bad = 0;
  long long bridges_first = -1, bridges_last = -1;
};
PairRun step_pair(const geometry::CellGraph& g, const water::WaterParams& wp,
                  const transport::TransportParams& tp,
                  const std::function<void(FlowProblem&)>& between) {
  FlowProblem one(MPI_COMM_SELF, g, wp, tp), two(MPI_COMM_SELF, g, wp, tp);
  const auto V0 = test::random_saturation_water(g, 0.02, 0.3, 47);
  transport::Loading L = loading_of("homogeneous");
  L.rate = 0.002;
  for (FlowProblem* f : {&one, &two}) {
    f->set_water(V0, true);
    f->set_loading(L);
  }
  const bool implicit = tp.scheme == "implicit";
  const double dt = implicit ? 1.0 : 0.05;
  const int steps = implicit ? 20 : 400;
  PairRun run;
  for (int k = 0; k < steps; ++k) {
    for (FlowProblem* f : {&one, &two}) {
      const auto r = implicit ? f->try_step(dt) : f->try_explicit_step(dt);
      REQUIRE(r.converged);
      f->accept();
    }
    between(two);
    const auto a = one.sample_state(), b = two.sample_state();
    for (const auto& [x, y] : {std::pair{a.water, b.water},
                               {a.psi, b.psi},
                               {a.sum_F_ell, b.sum_F_ell},
                               {a.boundary_rate, b.boundary_rate}})
      run.bad += same_bits(x, y) ? 0 : 1;
    run.bad += a.bridges == b.bridges ? 0 : 1;
    std::vector<double> S1, p1, u1, S2, p2, u2;
    one.cell_fields(S1, p1, u1);
    two.cell_fields(S2, p2, u2);
    for (std::size_t i = 0; i < S1.size(); ++i)
      run.bad +=
          (same_bits(S1[i], S2[i]) && same_bits(p1[i], p2[i]) && same_bits(u1[i], u2[i])) ? 0 : 1;
    const auto &e1 = one.committed_bridges(), &e2 = two.committed_bridges();
    for (std::size_t f = 0; f < g.n_faces(); ++f)
      run.bad += (same_bits(e1.V[f], e2.V[f]) && same_bits(e1.theta[f], e2.theta[f]) &&
                  same_bits(e1.F[f], e2.F[f]) && same_bits(e1.A[f], e2.A[f]))
                     ? 0
                     : 1;
    if (run.bridges_first < 0)
      run.bridges_first = a.bridges;
    run.bridges_last = a.bridges;
  }
  return run;
}

} // namespace

TEST_CASE("direct Jacobian assembly is bit for bit the product form", "[transport][jacobian]") {
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 5, 31, box);
  water::WaterParams wp;
  wp.s_rc = 0.9;
  for (const std::string load : {"fixed_flux", "reservoir", "homogeneous", "limiters"}) {
    INFO("loading " << load);
    transport::TransportParams tp;
    tp.rho_g = 1e-3;
    tp.limits.on = load == "limiters";
    transport::TransportParams tp_product = tp, tp_direct = tp;
    tp_product.jacobian = "product";
    tp_direct.jacobian = "direct";
    tp_direct.jacobian_pattern = "all"; // the product's pattern (formable: the case below)
    FlowProblem product(MPI_COMM_SELF, g, wp, tp_product), direct(MPI_COMM_SELF, g, wp, tp_direct);
    REQUIRE_FALSE(product.direct_jacobian());
    REQUIRE(direct.direct_jacobian());
    const auto V0 = test::random_saturation_water(g, 0.3, 0.95, 37);
    const transport::Loading L = loading_of(load == "limiters" ? "fixed_flux" : load);
    for (FlowProblem* f : {&product, &direct}) {
      f->set_water(V0, true);
      f->set_loading(L);
    }
    VecHandle X; // destroyed on every path, a failed REQUIRE included
    WP_PETSC(VecDuplicate(product.water(), X.out()));
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int step = 0; step < 4; ++step) {
      // Both solve the same step (the same numbers if their Jacobians agree), then J of each at
      // the same perturbed state.
      const auto rp = product.try_step(1.0), rd = direct.try_step(1.0);
      REQUIRE(rp.converged);
      REQUIRE(rd.converged);
      CHECK(rp.snes_iterations == rd.snes_iterations);
      CHECK(rp.ksp_iterations == rd.ksp_iterations);
      product.accept();
      direct.accept();
      const auto Vp = test::owned_water(product), Vd = test::owned_water(direct);
      std::size_t water_bits = 0;
      for (std::size_t i = 0; i < Vp.size(); ++i)
        water_bits += same_bits(Vp[i], Vd[i]) ? 0 : 1;
      CHECK(water_bits == 0);
      auto V = Vp;
      for (auto& v : V)
        v *= 1.0 + 0.01 * u(rng);
      PetscScalar* a = nullptr;
      WP_PETSC(VecGetArray(X, &a));
      std::copy(V.begin(), V.end(), a);
      WP_PETSC(VecRestoreArray(X, &a));
      product.try_step(2.0);
      product.reject();
      direct.try_step(2.0);
      direct.reject();
      Mat Jp = nullptr, Jd = nullptr;
      WP_PETSC(SNESGetJacobian(product.snes(), &Jp, nullptr, nullptr, nullptr));
      WP_PETSC(SNESGetJacobian(direct.snes(), &Jd, nullptr, nullptr, nullptr));
      product.form_jacobian(X, Jp, Jp);
      direct.form_jacobian(X, Jd, Jd);
      CHECK(differing_entries(Jp, Jd) == 0);
    }
  }
}

TEST_CASE("the formable pattern leaves out only J's zeros: the faces no bridge can reach",
          "[transport][jacobian]") {
  // A jittered cubic lattice: its 6 face neighbours are 0.06 apart (a bridge may form), the
  // small faces to edge and corner neighbours 0.5 apart (none can). J on the formable pattern
  // must hold J's values on every face pattern, bit for bit, and what it leaves out must be 0.
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 5, 31, box);
  water::WaterParams wp;
  wp.s_rc = 0.9;
  for (const std::string load : {"fixed_flux", "homogeneous", "limiters"}) {
    INFO("loading " << load);
    transport::TransportParams tp;
    tp.rho_g = 1e-3;
    tp.limits.on = load == "limiters";
    tp.jacobian = "direct";
    transport::TransportParams tp_all = tp, tp_formable = tp;
    tp_all.jacobian_pattern = "all";
    tp_formable.jacobian_pattern = "formable";
    FlowProblem all(MPI_COMM_SELF, g, wp, tp_all), formable(MPI_COMM_SELF, g, wp, tp_formable);
    const auto V0 = test::random_saturation_water(g, 0.3, 0.95, 37);
    for (FlowProblem* f : {&all, &formable}) {
      f->set_water(V0, true);
      f->set_loading(loading_of(load == "limiters" ? "fixed_flux" : load));
    }
    // The same step with either pattern (the preconditioners differ: solver tolerance).
    const auto ra = all.try_step(1.0), rf = formable.try_step(1.0);
    REQUIRE(ra.converged);
    REQUIRE(rf.converged);
    const auto Va = test::owned_water(all), Vf = test::owned_water(formable);
    for (std::size_t i = 0; i < Va.size(); ++i)
      CHECK(Vf[i] == Approx(Va[i]).epsilon(1e-9));
    all.reject();
    formable.reject();
    Mat Ja = nullptr, Jf = nullptr;
    WP_PETSC(SNESGetJacobian(all.snes(), &Ja, nullptr, nullptr, nullptr));
    WP_PETSC(SNESGetJacobian(formable.snes(), &Jf, nullptr, nullptr, nullptr));
    VecHandle X;
    WP_PETSC(VecDuplicate(all.water(), X.out()));
    WP_PETSC(VecCopy(all.water(), X));
    all.form_jacobian(X, Ja, Ja);
    formable.form_jacobian(X, Jf, Jf);
    PetscInt n = 0;
    MatGetLocalSize(Ja, &n, nullptr);
    std::size_t kept = 0, dropped = 0, bad = 0, dropped_nonzero = 0, nonzero_kept = 0;
    for (PetscInt r = 0; r < n; ++r) {
      PetscInt na = 0, nf = 0;
      const PetscInt *ca = nullptr, *cf = nullptr;
      const PetscScalar *va = nullptr, *vf = nullptr;
      MatGetRow(Ja, r, &na, &ca, &va);
      MatGetRow(Jf, r, &nf, &cf, &vf);
      PetscInt k = 0;
      for (PetscInt q = 0; q < na; ++q) {
        if (k < nf && cf[k] == ca[q]) {
          ++kept;
          nonzero_kept += va[q] != 0.0;
          bad += va[q] == vf[k] ? 0 : 1; // signed zeros may differ
          ++k;
        } else {
          ++dropped;
          dropped_nonzero += va[q] != 0.0;
        }
      }
      bad += k == nf ? 0 : 1; // every formable column is one of J's
      MatRestoreRow(Jf, r, &nf, &cf, &vf);
      MatRestoreRow(Ja, r, &na, &ca, &va);
    }
    CHECK(bad == 0);
    CHECK(dropped_nonzero == 0);
    CHECK(dropped > kept / 4); // the lattice's edge and corner faces: a real reduction
    CHECK(nonzero_kept > static_cast<std::size_t>(n)); // and J is not trivially diagonal
  }
}

TEST_CASE("reused evaluations are bit for bit fresh ones", "[transport][verification]") {
  // One problem reuses what it can; the other bumps the committed state's revision after every
  // accept (bridges_for_restore), which forces fresh evaluations of the committed state and of
  // the next solve. Trajectories, fields and sample numbers must agree bit for bit, through
  // steps with bridge ruptures and formations.
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 5, 43, box);
  water::WaterParams wp;
  for (const std::string scheme : {"implicit", "explicit"}) {
    INFO("scheme " << scheme);
    transport::TransportParams tp;
    tp.scheme = scheme;
    // A new revision: nothing cached survives.
    const PairRun run = step_pair(g, wp, tp, [](FlowProblem& f) { f.bridges_for_restore(); });
    INFO("bridges " << run.bridges_first << " -> " << run.bridges_last);
    CHECK(run.bridges_first != run.bridges_last); // the run went through topology changes
    CHECK(run.bad == 0);
  }
}

TEST_CASE("values-only evaluations are the full evaluations bit for bit",
          "[transport][verification]") {
  // What the explicit step and the diagnostics evaluate (Derivatives::Without: bridges over the
  // per-topology lists, ψ from the per-face weights, fluxes without their derivatives) against
  // the evaluation the Jacobian uses, at a perturbed water state, for every loading and for the
  // rule variants the scenes use; the derivative fields of the values-only evaluation are 0.
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 5, 43, box);
  std::size_t bad = 0, zero_bad = 0, bridged = 0;
  for (int variant = 0; variant < 4; ++variant) {
    water::WaterParams wp;
    transport::TransportParams tp;
    if (variant == 1) { // the capdem choices
      wp.angle_driver = water::AngleDriver::Pair;
      wp.rupture = water::RuptureRule::Authors;
      wp.s_rc = 0.95;
      tp.limits.on = true;
    } else if (variant == 2) {
      wp.area = water::AreaRule::Toroidal;
    } else if (variant == 3) {
      wp.theta_min = wp.theta_max; // a fixed angle
    }
    transport::WaterState st(MPI_COMM_SELF, g, wp);
    st.set_water(test::random_saturation_water(g, 0.05, 0.97, 5 + variant), true);
    std::mt19937_64 rng(variant);
    std::uniform_real_distribution<double> u(0.98, 1.02);
    std::vector<double> V(st.water_local().begin(), st.water_local().end());
    for (double& v : V)
      v *= u(rng);
    for (const std::string loading : {"fixed_flux", "reservoir", "homogeneous", "closed"}) {
      INFO("variant " << variant << " loading " << loading);
      transport::FlowOperator op(MPI_COMM_SELF, g, wp, tp);
      transport::Loading L = loading_of(loading);
      if (loading == "closed")
        L.mode = transport::Loading::Mode::Closed;
      op.set_loading(L);
      transport::FlowEval full, alone;
      op.evaluate(st.base(), V, full);
      // The values-only buffer first holds a full evaluation elsewhere (its derivative fields
      // must be cleared, not left over).
      op.evaluate(st.base(), st.water_local(), alone);
      op.evaluate_suction(st.base(), V, alone, TestFault::Kind::None,
                          transport::Derivatives::Without);
      op.evaluate_fluxes(st.base().bridges, alone, transport::Derivatives::Without);
      const auto &a = full.bridges, &b = alone.bridges;
      for (std::size_t f = 0; f < g.n_faces(); ++f) {
        bad += same_bits(a.V[f], b.V[f]) && same_bits(a.theta[f], b.theta[f]) &&
                       same_bits(a.F[f], b.F[f]) && same_bits(a.A[f], b.A[f]) &&
                       a.area_fallback[f] == b.area_fallback[f]
                   ? 0
                   : 1;
        bridged += st.bridges().active(f) ? 1 : 0;
      }
      // A values-only evaluation holds no derivative storage (emptied, not left over).
      zero_bad += b.dF_i.empty() && b.dF_j.empty() && b.dA_i.empty() && b.dA_j.empty() &&
                          alone.dpsi_face.empty() && alone.dpsi_self.empty() &&
                          alone.faces.dQ_dpsi_i.empty() && alone.faces.used.empty()
                      ? 0
                      : 1;
      for (std::size_t i = 0; i < g.n_owned; ++i)
        bad += same_bits(full.psi[i], alone.psi[i]) && same_bits(full.du[i], alone.du[i]) &&
                       same_bits(full.flux[i], alone.flux[i])
                   ? 0
                   : 1;
      CHECK_FALSE(b.derivatives);
      CHECK(a.derivatives);
      // The committed state's copy (FlowEval::assign_values) holds the same values and no
      // derivatives; the values-only buffer evaluated with derivatives again gets them back.
      transport::FlowEval kept;
      kept.assign_values(full);
      CHECK(kept.bridges.F == full.bridges.F);
      CHECK(kept.flux == full.flux);
      CHECK(kept.faces.Q == full.faces.Q);
      CHECK(kept.bridges.dF_i.empty());
      CHECK(kept.faces.dQ_dA.empty());
      op.evaluate(st.base(), V, alone);
      CHECK(alone.bridges.dF_i == full.bridges.dF_i);
      CHECK(alone.bridges.dA_j == full.bridges.dA_j);
      CHECK(alone.dpsi_face == full.dpsi_face);
      CHECK(alone.faces.dQ_dpsi_i == full.faces.dQ_dpsi_i);
    }
  }
  CHECK(bridged > 0);
  CHECK(bad == 0);
  CHECK(zero_bad == 0);
}

TEST_CASE("a released scratch evaluation changes no step: outputs may free it between steps",
          "[transport][verification]") {
  // The outputs free the solver callbacks' evaluation before a snapshot (release_scratch), so
  // that their transient arrays fit in its room. The next residual sizes it again: a problem
  // that releases it after every accepted step follows the one that keeps it bit for bit,
  // implicit and explicit, with and without the authors' limiters (their water field lives in
  // the scratch), through steps with bridge ruptures and formations.
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 5, 43, box);
  for (const bool limits : {false, true}) {
    for (const std::string scheme : {"implicit", "explicit"}) {
      INFO("scheme " << scheme << " limiters " << limits);
      water::WaterParams wp;
      transport::TransportParams tp;
      tp.scheme = scheme;
      if (limits) {
        wp.angle_driver = water::AngleDriver::Pair;
        wp.rupture = water::RuptureRule::Authors;
        wp.s_rc = 0.95;
        tp.limits.on = true;
      }
      const PairRun run = step_pair(g, wp, tp, [](FlowProblem& f) { f.release_scratch(); });
      INFO("bridges " << run.bridges_first << " -> " << run.bridges_last);
      CHECK(run.bridges_first != run.bridges_last); // the run went through topology changes
      CHECK(run.bad == 0);
    }
  }
}
