// Verification of the implicit water transport (MODEL.md §4): flow direction and equilibrium,
// hydrostatics, exact conservation, first-order convergence of backward Euler and second-order
// convergence of BDF2, agreement with the explicit baseline, bounds, and the analytic Jacobian
// against finite differences.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "support/flow_helpers.hpp"
#include "support/scoped_options.hpp"
#include "support/test_graphs.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/time_stepper.hpp"
#include "wetpack/water/stress.hpp"

using namespace wetpack;
using transport::FlowProblem;

namespace {

using test::owned_water;
using test::total;

/// Fixed-Δt backward Euler (no controller): the convergence-order tests need exact steps.
void run_fixed(FlowProblem& flow, double dt, int steps) {
  for (int k = 0; k < steps; ++k) {
    auto r = flow.try_step(dt);
    REQUIRE(r.converged);
    flow.accept();
  }
}

} // namespace

TEST_CASE("two cells: water flows toward higher suction and they end at equal suction",
          "[transport][verification]") {
  // Reference: MODEL.md §4, Q_ij ∝ (ψ_i − ψ_j): water flows toward higher suction.
  test::ScopedOptions o{{"-flow_snes_rtol", "1e-12"}, {"-flow_ksp_rtol", "1e-14"}};
  auto g = test::chain_graph(2, 1.0, 0.5, 1.0, 0.5);
  water::WaterParams wp;
  wp.theta_min = wp.theta_max = water::deg_to_rad(20.0);
  transport::TransportParams tp;
  FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  flow.set_water(std::vector<double>{0.15, 0.30}, true); // S = 0.3 and 0.6
  std::vector<double> S, psi, du;
  flow.cell_fields(S, psi, du);
  REQUIRE(psi[0] > psi[1]); // the drier cell has the higher suction
  const double before = 0.45;
  auto r = flow.try_step(0.5);
  REQUIRE(r.converged);
  flow.accept();
  auto V = owned_water(flow);
  CHECK(V[0] > 0.15); // water moved into the higher-suction cell
  CHECK(total(V) == Approx(before).epsilon(1e-13));
  run_fixed(flow, 50.0, 60);
  flow.cell_fields(S, psi, du);
  CHECK(std::abs(psi[0] - psi[1]) < 1e-9 * std::abs(psi[0]));
  CHECK(S[0] == Approx(S[1]).epsilon(1e-8));
}

TEST_CASE("hydrostatic column: steady state has psi_i - psi_j = rho g (z_i - z_j)",
          "[transport][verification]") {
  // Reference: MODEL.md §4 equilibrium under gravity.
  test::ScopedOptions o{
      {"-flow_snes_rtol", "1e-12"}, {"-flow_snes_atol", "1e-16"}, {"-flow_ksp_rtol", "1e-14"}};
  const int n = 10;
  auto g = test::chain_graph(n, 1.0, 0.5, 1.0, 0.5);
  water::WaterParams wp;
  wp.theta_min = wp.theta_max = water::deg_to_rad(20.0);
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  flow.set_uniform_saturation(0.5);
  auto r = flow.try_step(1.0);
  REQUIRE(r.converged);
  flow.accept();
  // Water drains downward: the centre of mass of the water sinks (without gravity the chain
  // is symmetric about its middle and the centre of mass stays there).
  auto V1 = owned_water(flow);
  double com = 0.0;
  for (int k = 0; k < n; ++k)
    com += k * V1[k];
  com /= total(V1);
  CHECK(com < 0.5 * (n - 1) - 1e-6);
  transport::TimeStepper stepper(flow, tp);
  for (int k = 0; k < 400; ++k)
    stepper.accept(stepper.try_step(1e4));
  std::vector<double> S, psi, du;
  flow.cell_fields(S, psi, du);
  for (int k = 0; k + 1 < n; ++k) {
    // z_{k+1} − z_k = 1: suction grows with height by ρg per unit height.
    CHECK(psi[k + 1] - psi[k] == Approx(tp.rho_g).epsilon(1e-6));
  }
  CHECK(total(owned_water(flow)) == Approx(0.25 * n).epsilon(1e-12));
}

TEST_CASE("closed sample keeps its water to 1e-12 over 100 large steps",
          "[transport][verification]") {
  // Tolerances: Newton rtol 1e-10 and GMRES rtol 1e-14 (the Newton update of a conservative
  // residual keeps Σ V_w exactly when the linear solve is tight; see README).
  test::ScopedOptions o{{"-flow_snes_rtol", "1e-10"}, {"-flow_ksp_rtol", "1e-14"}};
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 6, 7, box);
  water::WaterParams wp;
  transport::TransportParams tp;
  FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  flow.set_water(test::random_saturation_water(g, 0.2, 0.8, 3), true);
  const double w0 = total(owned_water(flow));
  run_fixed(flow, 20.0, 100);
  const double w1 = total(owned_water(flow));
  CHECK(std::abs(w1 - w0) / w0 < 1e-12);
  auto s = flow.sample_state();
  CHECK(s.bridges > 0);
}

TEST_CASE("a direct solve (preonly LU) is Newton's method: its factors are rebuilt every "
          "iteration whatever -transport_pc_reuse says",
          "[transport][verification]") {
  // With the reuse policy a direct solve would keep the first factors for the whole step
  // (it always reports one iteration): the chord method, linear convergence, more iterations.
  test::ScopedOptions o{{"-flow_ksp_type", "preonly"}, {"-flow_pc_type", "lu"}};
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 6, 7, box);
  water::WaterParams wp;
  transport::TransportParams reuse, rebuild;
  reuse.pc_reuse = 2.0;
  rebuild.pc_reuse = 0.0;
  FlowProblem a(MPI_COMM_SELF, g, wp, reuse), b(MPI_COMM_SELF, g, wp, rebuild);
  transport::Loading L;
  L.mode = transport::Loading::Mode::FixedFlux;
  const auto V0 = test::random_saturation_water(g, 0.3, 0.8, 5);
  for (FlowProblem* f : {&a, &b}) {
    f->set_water(V0, true);
    f->set_loading(L);
  }
  int newton = 0;
  for (int k = 0; k < 5; ++k) {
    const auto ra = a.try_step(2.0), rb = b.try_step(2.0);
    INFO("step " << k << ": " << ra.reason << " / " << rb.reason);
    REQUIRE(ra.converged);
    REQUIRE(rb.converged);
    CHECK(ra.snes_iterations == rb.snes_iterations);
    newton += ra.snes_iterations;
    a.accept();
    b.accept();
  }
  const auto Va = owned_water(a), Vb = owned_water(b);
  for (std::size_t i = 0; i < Va.size(); ++i)
    CHECK(Va[i] == Vb[i]); // the same Newton iterates, bit for bit
  CHECK(newton >= 5 * 2);  // each step took a real Newton solve (not a no-op)
}

namespace {

/// The water of a smooth fixed-angle problem (4×4×4 lattice, random S in 0.3–0.6) after time
/// T in fixed steps dt, with the time scheme `scheme` ("be", "bdf2" or "explicit").
const geometry::CellGraph& smooth_problem_graph() {
  static geometry::Box box;
  static const auto g = test::lattice_graph(4, 4, 4, 11, box);
  return g;
}

std::vector<double> smooth_problem_start() {
  return test::random_saturation_water(smooth_problem_graph(), 0.3, 0.6, 5);
}

std::vector<double> smooth_problem_water(double dt, const std::string& scheme) {
  const auto& g = smooth_problem_graph();
  water::WaterParams wp;
  wp.theta_min = wp.theta_max = water::deg_to_rad(30.0); // smooth problem, no angle kinks
  transport::TransportParams p;
  p.scheme = scheme == "explicit" ? "explicit" : "implicit";
  p.time_scheme = scheme == "bdf2" ? "bdf2" : "be";
  const double T = 0.4;
  FlowProblem flow(MPI_COMM_SELF, g, wp, p);
  flow.set_water(smooth_problem_start(), true);
  const int steps = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < steps; ++k) {
    auto r = scheme == "explicit" ? flow.try_explicit_step(dt) : flow.try_step(dt);
    REQUIRE(r.converged);
    flow.accept();
  }
  return owned_water(flow);
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

/// The smooth problem's reference (dt = T/512) and its errors at T/8, T/16, T/32.
struct ErrorLadder {
  std::vector<double> ref;
  double e1 = 0, e2 = 0, e3 = 0;
};

ErrorLadder error_ladder(const std::string& scheme) {
  const double T = 0.4;
  ErrorLadder l;
  l.ref = smooth_problem_water(T / 512, scheme);
  auto err = [&](double dt) { return max_difference(smooth_problem_water(dt, scheme), l.ref); };
  l.e1 = err(T / 8);
  l.e2 = err(T / 16);
  l.e3 = err(T / 32);
  return l;
}

} // namespace

TEST_CASE("backward Euler is first order in dt and agrees with forward Euler at small dt",
          "[transport][verification]") {
  test::ScopedOptions o{
      {"-flow_snes_rtol", "1e-12"}, {"-flow_snes_atol", "1e-15"}, {"-flow_ksp_rtol", "1e-14"}};
  const auto l = error_ladder("be");
  INFO("errors " << l.e1 << " " << l.e2 << " " << l.e3);
  REQUIRE(l.e1 > 1e-9); // the problem is not trivially steady
  CHECK(l.e1 / l.e2 == Approx(2.0).margin(0.35));
  CHECK(l.e2 / l.e3 == Approx(2.0).margin(0.3));
  // Forward Euler at a small step agrees with the implicit reference to its own O(dt) error.
  const double ee = max_difference(smooth_problem_water(0.4 / 512, "explicit"), l.ref);
  CHECK(ee < 0.5 * l.e3);
}

TEST_CASE("BDF2 is second order in dt, more accurate than backward Euler at the same step, and "
          "conserves water",
          "[transport][verification]") {
  // Variable-step BDF2 with ω = 1 after its first (backward Euler) step: the error falls 4× per
  // halving of dt; its first step's local error O(dt²) stays O(dt²) globally.
  test::ScopedOptions o{
      {"-flow_snes_rtol", "1e-12"}, {"-flow_snes_atol", "1e-15"}, {"-flow_ksp_rtol", "1e-14"}};
  const auto l = error_ladder("bdf2");
  INFO("errors " << l.e1 << " " << l.e2 << " " << l.e3);
  REQUIRE(l.e1 > 1e-10);
  CHECK(l.e1 / l.e2 == Approx(4.0).margin(0.7));
  CHECK(l.e2 / l.e3 == Approx(4.0).margin(0.7));
  // Far smaller than backward Euler's error at the same step.
  const double be = max_difference(smooth_problem_water(0.4 / 32, "be"), l.ref);
  CHECK(l.e3 < 0.2 * be);
  // The closed lattice keeps its water: Σ c (V^n − V^{n−1}) is zero as well.
  CHECK(total(smooth_problem_water(0.4 / 8, "bdf2")) ==
        Approx(total(smooth_problem_start())).epsilon(1e-12));
}

TEST_CASE("neither bound strategy leaves 0 < S < 1", "[transport][verification]") {
  for (const char* strategy : {"precheck", "vi"}) {
    DYNAMIC_SECTION("strategy " << strategy) {
      geometry::Box box;
      auto g = test::lattice_graph(4, 4, 6, 13, box);
      water::WaterParams wp;
      transport::TransportParams tp;
      tp.bounds = std::string(strategy) == "vi" ? transport::BoundStrategy::VI
                                                : transport::BoundStrategy::PreCheck;
      FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
      // Nearly saturated and nearly dry cells side by side, strong inflow at the top.
      auto V = test::random_saturation_water(g, 0.02, 0.97, 17);
      flow.set_water(V, true);
      transport::Loading L;
      L.mode = transport::Loading::Mode::FixedFlux;
      L.phase = transport::Phase::Wetting;
      L.delta_p = 0.5;
      flow.set_loading(L);
      transport::TimeStepper stepper(flow, tp);
      // Up to t = 2.5 (about 50 steps of the step control before the seventeenth session, 15
      // of today's; it was 40 steps before): at t ≈ 2.93 a top cell reaches S = 1 − 1e-6 under this
      // fixed-flux inflow (400× the default driving) and every step fails down to dt_min with
      // either strategy and either step control (README "Known limitations").
      for (int k = 0; k < 400 && stepper.state().time < 2.5; ++k) {
        stepper.accept(stepper.try_step(5.0));
        auto s = flow.sample_state();
        REQUIRE(s.max_S < 1.0);
        REQUIRE(s.min_S > 0.0);
      }
      CHECK(stepper.state().time >= 2.5);
    }
  }
}

TEST_CASE("analytic Jacobian matches central finite differences", "[transport][jacobian]") {
  // States perturbed off the kinks: bridges with free and clamped angles, cells above S_rc.
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 4, 19, box);
  water::WaterParams wp; // 5–60°, paper driver, S_rc 0.98
  wp.s_rc = 0.9;         // more cells in the air branch
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  flow.set_water(test::random_saturation_water(g, 0.3, 0.95, 23), true);
  transport::Loading L;
  L.mode = transport::Loading::Mode::FixedFlux;
  flow.set_loading(L);
  // Move the angles off θ_min with a few steps, then evaluate at a perturbed trial state.
  for (int k = 0; k < 3; ++k) {
    auto r = flow.try_step(1.0);
    REQUIRE(r.converged);
    flow.accept();
  }
  auto V = owned_water(flow);
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& v : V)
    v *= 1.0 + 0.01 * u(rng);
  const std::size_t n = V.size();
  VecHandle X, Fp, Fm; // destroyed on every path, a failed REQUIRE included
  WP_PETSC(VecDuplicate(flow.water(), X.out()));
  WP_PETSC(VecDuplicate(X, Fp.out()));
  WP_PETSC(VecDuplicate(X, Fm.out()));
  auto set = [&](const std::vector<double>& v) {
    PetscScalar* a = nullptr;
    WP_PETSC(VecGetArray(X, &a));
    std::copy(v.begin(), v.end(), a);
    WP_PETSC(VecRestoreArray(X, &a));
  };
  // The step being "solved": dt = 2 from the committed state.
  flow.try_step(2.0);
  flow.reject();
  set(V);
  Mat J = nullptr; // the solver's, not ours
  WP_PETSC(SNESGetJacobian(flow.snes(), &J, nullptr, nullptr, nullptr));
  REQUIRE_NOTHROW(flow.form_jacobian(X, J, J));
  int free_angles = 0, clamped = 0;
  double diff2 = 0.0, norm2 = 0.0;
  const double h = 1e-7;
  for (std::size_t k = 0; k < n; ++k) {
    auto vp = V, vm = V;
    const double step = h * std::max(V[k], 1e-3);
    vp[k] += step;
    vm[k] -= step;
    set(vp);
    flow.form_function(X, Fp);
    set(vm);
    flow.form_function(X, Fm);
    const PetscScalar *fp = nullptr, *fm = nullptr;
    WP_PETSC(VecGetArrayRead(Fp, &fp));
    WP_PETSC(VecGetArrayRead(Fm, &fm));
    for (std::size_t i = 0; i < n; ++i) {
      const double fd = (fp[i] - fm[i]) / (2.0 * step);
      PetscScalar a = 0.0;
      PetscInt row = static_cast<PetscInt>(i), col = static_cast<PetscInt>(k);
      WP_PETSC(MatGetValues(J, 1, &row, 1, &col, &a));
      diff2 += (a - fd) * (a - fd);
      norm2 += a * a;
    }
    WP_PETSC(VecRestoreArrayRead(Fp, &fp));
    WP_PETSC(VecRestoreArrayRead(Fm, &fm));
  }
  // Angle classes of the committed state (both must be present for the test to mean something).
  const auto& net = flow.bridges();
  for (std::size_t f = 0; f < g.n_faces(); ++f)
    if (net.active(f)) {
      const double th = net.committed_theta(f);
      (th > wp.theta_min + 1e-9 && th < wp.theta_max - 1e-9) ? ++free_angles : ++clamped;
    }
  INFO("free " << free_angles << " clamped " << clamped);
  CHECK(free_angles > 0);
  CHECK(clamped > 0);
  CHECK(std::sqrt(diff2 / norm2) < 1e-6);
}

TEST_CASE("2500-cell sample: per-cell and sample suction and stresses agree",
          "[transport][water][verification]") {
  // MODEL.md §3: Σ_i V_cell,i S_i ψ_i = V_box S_r ψ and tr(σ_cap + σ_air) = −3 S_r ψ, on a
  // tessellated 2500-grain sample with bridges and cells above S_rc.
  geometry::Box box;
  auto g = test::lattice_graph(10, 10, 25, 31, box);
  REQUIRE(g.n_owned == 2500);
  water::WaterParams wp;
  transport::TransportParams tp;
  FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
  flow.set_water(test::random_saturation_water(g, 0.05, 0.995, 37), true);
  std::vector<double> S, psi, du;
  flow.cell_fields(S, psi, du);
  const auto s = flow.sample_state();
  REQUIRE(s.bridges > 5000);
  double lhs = 0.0, trace = 0.0;
  int above = 0;
  const auto& be = flow.committed_bridges();
  std::vector<water::StressBridge> sb;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    lhs += g.volume[i] * S[i] * psi[i];
    above += S[i] > wp.s_rc;
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
      if (flow.bridges().active(f))
        sb.push_back({be.F[f], g.face_distance[f], g.face_normal[f], flow.bridges().share(f)});
  }
  REQUIRE(above > 0);
  const water::StressTensor cap = water::capillary_stress(box.volume(), sb);
  const water::StressTensor air = water::air_stress(s.sum_du_V, box.volume());
  trace = water::trace(cap) + water::trace(air);
  CHECK(lhs == Approx(box.volume() * s.saturation * s.psi).epsilon(1e-12));
  CHECK(trace == Approx(-3.0 * s.saturation * s.psi).epsilon(1e-12));
}

TEST_CASE("force at contact (the authors' code): every bridge carries Soulie's force at zero gap",
          "[transport][verification]") {
  // The authors' code zeroes the gap before Soulié's force reads it; with the option every
  // bridge's committed force is soulie_force at D = 0 bit for bit, and with the default it is
  // the gap's force, smaller wherever the gap is positive (a = -1.1 v^-0.53 < 0). Fails
  // without the option's one line in BridgeNetwork::set_gap.
  geometry::Box box;
  auto g = test::lattice_graph(4, 4, 5, 11, box);
  for (const bool contact : {false, true}) {
    INFO("force_at_contact " << contact);
    water::WaterParams wp;
    wp.force_at_contact = contact;
    transport::TransportParams tp;
    FlowProblem flow(MPI_COMM_SELF, g, wp, tp);
    flow.set_water(test::random_saturation_water(g, 0.3, 0.7, 5), true);
    const transport::BridgeEval& e = flow.committed_bridges();
    const transport::BridgeNetwork& net = flow.bridges();
    std::size_t separated = 0, wrong = 0, weaker = 0;
    for (const int f : net.active_faces()) {
      const auto fu = static_cast<std::size_t>(f);
      const double ri = g.radius[static_cast<std::size_t>(net.owner(fu))];
      const double rj = g.radius[static_cast<std::size_t>(g.face_cell[fu])];
      const double at_gap =
          water::soulie_force(ri, rj, net.gap(fu), e.V[fu], wp.gamma, e.theta[fu]).F;
      const double at_zero = water::soulie_force(ri, rj, 0.0, e.V[fu], wp.gamma, e.theta[fu]).F;
      if (net.gap(fu) > 1e-3) {
        ++separated;
        weaker += at_gap < at_zero ? 1 : 0;
      }
      // A mirrored face carries its pair's force, whose gap may differ in the last bit
      // ((ℓ − R_i) − R_j against (ℓ − R_j) − R_i): the gap's force to 1e-12.
      wrong +=
          (contact ? e.F[fu] == at_zero : std::abs(e.F[fu] - at_gap) <= 1e-12 * at_gap) ? 0 : 1;
    }
    CHECK(separated > 50);
    CHECK(weaker == separated);
    CHECK(wrong == 0);
  }
  water::WaterParams exact;
  exact.force_at_contact = true;
  exact.law = water::BridgeLaw::Exact;
  CHECK_THROWS_WITH(water::validate(exact), Catch::Contains("-bridge_force_gap"));
}
