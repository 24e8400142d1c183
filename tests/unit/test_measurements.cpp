// Unit tests of the measured-data comparison (paper §"Comparison with experiments", Table 2;
// MODEL.md §7): the per-branch Pearson correlation r_c, the normalisation ψ̄ = ψ d̄/γ and
// S_eff = (Θ − Θ_min)/(Θ_max − Θ_min), CSV errors and the material table.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "wetpack/core/error.hpp"
#include "wetpack/scene/measurements.hpp"

using namespace wetpack::scene;

namespace {

/// A file in a per-process temporary directory holding `text`; removed on destruction.
struct TempCsv {
  explicit TempCsv(const std::string& name, const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("wetpack_measurements_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    path = (dir / name).string();
    std::ofstream(path) << text;
  }
  ~TempCsv() { std::filesystem::remove(path); }
  std::string path;
};

/// The message of the InputError thrown by `f`, or "" (and a failure) when none is thrown.
template <class F> std::string input_error(F&& f) {
  try {
    f();
  } catch (const wetpack::InputError& e) {
    return e.what();
  }
  FAIL("no InputError thrown");
  return "";
}

/// Pearson's r written out independently of the library.
double pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    syy += y[i] * y[i];
    sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / std::sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
}

const Material kUnit{"unit", 1000.0, 1.0, 1.0, 5.0, 60.0};

} // namespace

TEST_CASE("measurements: r_c = 1 when the simulated branch is an affine map of the data",
          "[measurements][unit]") {
  Branch sim;
  for (int i = 0; i <= 10; ++i) {
    sim.S.push_back(0.1 * i);
    sim.psi_bar.push_back(2.0 + 3.0 * 0.1 * i); // linear, so interpolation is exact
  }
  std::vector<MeasuredPoint> meas;
  for (double s : {0.05, 0.22, 0.37, 0.61, 0.93})
    meas.push_back({s, 1.0 + 0.5 * (2.0 + 3.0 * s), kWetting});
  CHECK(branch_correlation(sim, meas, kWetting) == Approx(1.0).margin(1e-12));
  for (auto& p : meas)
    p.psi_bar = -p.psi_bar;
  CHECK(branch_correlation(sim, meas, kWetting) == Approx(-1.0).margin(1e-12));
}

TEST_CASE("measurements: r_c has the exact value 0.9 on a worked five-point case",
          "[measurements][unit]") {
  // Simulated ψ̄ = S, so the interpolated values are x = 0.1, 0.3, 0.5, 0.7, 0.9.
  // Measured y = 1, 2, 3, 5, 4: Σdx dy = 1.8, Σdx² = 0.4, Σdy² = 10, r = 1.8/√4 = 0.9.
  const Branch sim{{0.0, 1.0}, {0.0, 1.0}};
  const std::vector<MeasuredPoint> meas{{0.1, 1.0, kDrainage},
                                        {0.3, 2.0, kDrainage},
                                        {0.5, 3.0, kDrainage},
                                        {0.7, 5.0, kDrainage},
                                        {0.9, 4.0, kDrainage}};
  CHECK(branch_correlation(sim, meas, kDrainage) == Approx(0.9).epsilon(1e-12));
  CHECK(std::isnan(branch_correlation(sim, meas, kWetting))); // no wetting points
}

TEST_CASE("measurements: r_c interpolates an unsorted branch and skips points out of range",
          "[measurements][unit]") {
  // Unsorted, with a repeated S (ψ̄ 3 and 5 averaged to 4) and a NaN pair to be dropped.
  const Branch sim{{0.5, 0.0, 1.0, 0.25, 0.5, 0.7}, {3.0, 10.0, 1.0, 6.0, 5.0, std::nan("")}};
  // Sorted curve: (0, 10), (0.25, 6), (0.5, 4), (1, 1).
  const std::vector<MeasuredPoint> meas{
      {0.1, 9.0, kWetting},   // sim 10 − 0.4·4 = 8.4
      {0.3, 5.0, kWetting},   // sim 6 − 0.2·2 = 5.6
      {0.5, 4.5, kWetting},   // sim 4
      {0.8, 1.5, kWetting},   // sim 4 − 0.6·3 = 2.2
      {1.0, 1.2, kWetting},   // sim 1 (end point counts)
      {1.2, 50.0, kWetting},  // outside the simulated range: ignored
      {-0.1, 0.0, kWetting},  // outside: ignored
      {0.4, 99.0, kDrainage}, // other branch: ignored
  };
  const std::vector<double> m{9.0, 5.0, 4.5, 1.5, 1.2};
  const std::vector<double> s{8.4, 5.6, 4.0, 2.2, 1.0};
  CHECK(branch_correlation(sim, meas, kWetting) == Approx(pearson(m, s)).epsilon(1e-12));
}

TEST_CASE("measurements: r_c is NaN with fewer than three points or a flat series",
          "[measurements][unit]") {
  const Branch sim{{0.0, 1.0}, {0.0, 1.0}};
  const std::vector<MeasuredPoint> two{{0.2, 1.0, kWetting}, {0.4, 2.0, kWetting}};
  CHECK(std::isnan(branch_correlation(sim, two, kWetting)));
  const std::vector<MeasuredPoint> flat{
      {0.2, 1.0, kWetting}, {0.4, 1.0, kWetting}, {0.6, 1.0, kWetting}};
  CHECK(std::isnan(branch_correlation(sim, flat, kWetting)));
  const Branch one{{0.5}, {1.0}};
  CHECK(std::isnan(branch_correlation(one, flat, kWetting)));
  const Branch bad{{0.0, 1.0}, {0.0}};
  CHECK_THROWS_AS(branch_correlation(bad, flat, kWetting), std::invalid_argument);
}

TEST_CASE("measurements: head and Theta are normalised to psi_bar and S_eff",
          "[measurements][unit]") {
  const Material& mix = find_material("heinse_mix"); // ρ 1000, γ 0.073, d̄ 1 mm
  const TempCsv csv("head_theta.csv", "# Heinse et al. (2007), synthetic\n"
                                      "\n"
                                      "label, Theta ,head,branch,depth\r\n"
                                      "a,0.5,0.1,drainage,3\n"
                                      "  # a comment inside the data\n"
                                      "b,0.32,0.02,Wetting,x\n");
  const auto pts = read_measurements(csv.path, mix, 0.32, 0.75);
  REQUIRE(pts.size() == 2);
  CHECK(pts[0].psi_bar == Approx(0.1 * 1000.0 * 9.81 * 1.0e-3 / 0.073));
  CHECK(pts[0].S_eff == Approx((0.5 - 0.32) / (0.75 - 0.32)));
  CHECK(pts[0].branch == kDrainage);
  CHECK(pts[1].psi_bar == Approx(0.02 * 9810.0 * 1.0e-3 / 0.073));
  CHECK(pts[1].S_eff == Approx(0.0).margin(1e-15));
  CHECK(pts[1].branch == kWetting);
  // Round trip through the conversion helpers.
  CHECK(head_m(pts[0].psi_bar, mix) == Approx(0.1));
  CHECK(psi_si(pts[0].psi_bar, mix) == Approx(981.0));
}

TEST_CASE("measurements: psi in Pa, psi_bar and S columns", "[measurements][unit]") {
  const Material& dury = find_material("dury_water"); // γ 0.07025, d̄ 0.27 mm
  const TempCsv pa("psi_pa.csv", "branch,psi,S\nwetting,2000,0.4\n");
  const auto p = read_measurements(pa.path, dury, std::nan(""), std::nan(""));
  REQUIRE(p.size() == 1);
  CHECK(p[0].psi_bar == Approx(2000.0 * 0.27e-3 / 0.07025));
  CHECK(p[0].S_eff == 0.4);
  const TempCsv bar("psi_bar.csv", "S,psi_bar,branch\n0.6,7.5,drainage\n");
  const auto q = read_measurements(bar.path, dury, 0.0, 1.0);
  REQUIRE(q.size() == 1);
  CHECK(q[0].psi_bar == 7.5);
  CHECK(q[0].S_eff == 0.6);
  CHECK(q[0].branch == kDrainage);
}

TEST_CASE("measurements: malformed CSV raises InputError naming file and line",
          "[measurements][unit]") {
  const auto rejects = [](const std::string& text, const std::string& expect) {
    const TempCsv csv("bad.csv", text);
    const std::string msg = input_error([&] { read_measurements(csv.path, kUnit, 0.0, 1.0); });
    INFO("message: " << msg);
    CHECK(msg.find(csv.path) != std::string::npos);
    CHECK(msg.find(expect) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  };
  rejects("# c\nS,psi_bar,branch\n0.1,1,wetting\n0.2,2\n", "bad.csv:4:");
  rejects("S,psi_bar,branch\n0.1,abc,wetting\n", "bad.csv:2: psi_bar value 'abc'");
  rejects("S,psi_bar,branch\n0.1,nan,wetting\n", "bad.csv:2:");
  rejects("S,psi_bar,branch\n0.1,,wetting\n", "bad.csv:2:");
  rejects("S,psi_bar,branch\n0.1,1,wetting\n0.2,2,imbibition\n", "bad.csv:3: unknown branch");
  rejects("S,psi_bar,branch\n0.1,1,wetting,7\n", "bad.csv:2:");
  rejects("S,branch\n0.1,wetting\n", "'psi', 'head', 'psi_bar'");
  rejects("psi,branch\n1,wetting\n", "'S', 'Theta'");
  rejects("psi,S\n1,0.5\n", "'branch'");
  rejects("psi,head,S,branch\n1,2,0.5,wetting\n", "more than one");
  rejects("# only a comment\n", "no header");
  rejects("S,psi_bar,branch\n", "no data rows");
  // A Theta column needs Theta_max > Theta_min.
  const TempCsv theta("bad_theta.csv", "Theta,psi_bar,branch\n0.4,1,wetting\n");
  const std::string msg = input_error([&] { read_measurements(theta.path, kUnit, 0.5, 0.5); });
  CHECK(msg.find(theta.path) != std::string::npos);
  CHECK(msg.find("Theta_max > Theta_min") != std::string::npos);
}

TEST_CASE("measurements: a missing file raises InputError naming it", "[measurements][unit]") {
  const std::string path = "/nonexistent_dir_wetpack/measured.csv";
  const std::string msg = input_error([&] { read_measurements(path, kUnit, 0.0, 1.0); });
  CHECK(msg.find(path) != std::string::npos);
}

TEST_CASE("measurements: Table 2 materials", "[measurements][unit]") {
  const auto table = table2_materials();
  REQUIRE(table.size() == 7);
  const auto& profile = find_material("heinse_profile");
  CHECK(profile.rho == 1000.0);
  CHECK(profile.gamma == 0.073);
  CHECK(profile.d_mean == Approx(0.7e-3));
  CHECK(profile.theta_min_deg == 5.0);
  CHECK(profile.theta_max_deg == 60.0);
  CHECK(find_material("heinse_turface").d_mean == Approx(1.5e-3));
  CHECK(find_material("heinse_mix").d_mean == Approx(1.0e-3));
  const auto& b2 = find_material("dury_butanol2");
  CHECK(b2.rho == 996.0);
  CHECK(b2.gamma == 0.04405);
  CHECK(b2.d_mean == Approx(0.27e-3));
  const auto& b6 = find_material("dury_butanol6");
  CHECK(b6.rho == 989.0);
  CHECK(b6.gamma == 0.03075);
  CHECK(find_material("dury_water").gamma == 0.07025);
  const auto& oil = find_material("culligan_soltrol");
  CHECK(oil.gamma == 0.0378);
  CHECK(oil.d_mean == Approx(0.85e-3));
  CHECK(oil.theta_min_deg == 72.0);
  CHECK(oil.theta_max_deg == 105.0);
  // ψ̄ = 10 for Heinse Mix: ψ = 10·0.073/0.001 = 730 Pa, head = 730/9810 m.
  CHECK(psi_si(10.0, find_material("heinse_mix")) == Approx(730.0));
  CHECK(head_m(10.0, find_material("heinse_mix")) == Approx(730.0 / 9810.0));
}

TEST_CASE("measurements: an unknown material name lists the valid ones", "[measurements][unit]") {
  const std::string msg = input_error([] { find_material("heinse_sand"); });
  INFO("message: " << msg);
  CHECK(msg.find("heinse_sand") != std::string::npos);
  for (const auto& m : table2_materials())
    CHECK(msg.find(m.name) != std::string::npos);
}
