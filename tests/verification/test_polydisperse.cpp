// Verification of polydisperse generation (MODEL.md §1, §6): scene::Sample generates a clipped
// lognormal packing (radius ratio 4) and a sieve-curve packing (ratio 4, curve written here)
// by random insertion, growth and relaxation, and tessellates it. Checks: nominal porosity
// within ±0.003 of the target, radii inside and spanning [radius_min, radius_max], cell
// volumes adding up to the box (1e-12 relative), and the drawn radii following the requested
// number distribution: Kolmogorov–Smirnov distance to the CDF computed here independently
// (lognormal: Φ((ln r − ln r_m)/σ) with atoms at the clipping bounds; sieve: number density
// ∝ (dF_mass/dd)/d³ integrated in closed form per linear segment) below the 1 % critical
// value 1.63/√n.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <vector>

#include "wetpack/scene/sample.hpp"

using namespace wetpack;

namespace {

scene::SampleOptions base_options() {
  scene::SampleOptions o;
  o.dem.global_damping = 0.1; // as read_sample_options
  o.compaction.growth_rate = 4e-3;
  o.compaction.ke_threshold = 1e-8;
  o.cache = false;
  o.tess_halo = 4.0;
  o.packing.aspect = {1.0, 1.0, 2.0};
  o.packing.seed = 7;
  return o;
}

/// sup_r |F_n(r) − F(r)| with F given by its left limit F(r⁻) and value F(r).
double ks_distance(std::vector<double> r, const std::function<double(double)>& cdf,
                   const std::function<double(double)>& cdf_left) {
  std::sort(r.begin(), r.end());
  const double n = static_cast<double>(r.size());
  double d = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    // Empirical CDF just below r_i is (first index of r_i)/n, at r_i it is (last index + 1)/n.
    const std::size_t lo =
        static_cast<std::size_t>(std::lower_bound(r.begin(), r.end(), r[i]) - r.begin());
    const std::size_t hi =
        static_cast<std::size_t>(std::upper_bound(r.begin(), r.end(), r[i]) - r.begin());
    d = std::max({d, std::abs(hi / n - cdf(r[i])), std::abs(lo / n - cdf_left(r[i]))});
  }
  return d;
}

void check_sample(const scene::Sample& s, double porosity, double r_min, double r_max,
                  double r_high, std::vector<double>& radii) {
  const auto& sum = s.summary();
  const auto& g = s.graph();
  INFO("porosity " << sum.porosity_nominal << " grains " << sum.n_grains << " Z "
                   << sum.coordination << " steps " << sum.dem_steps << " box " << s.box().length.x
                   << " x " << s.box().length.y << " x " << s.box().length.z);
  CHECK(std::abs(sum.porosity_nominal - porosity) <= 0.003);
  CHECK(std::abs(sum.cell_volume_sum - sum.box_volume) / sum.box_volume < 1e-12);
  radii.assign(g.radius.begin(), g.radius.begin() + static_cast<long>(g.n_owned));
  const auto [lo, hi] = std::minmax_element(radii.begin(), radii.end());
  INFO("radii " << *lo << " .. " << *hi);
  CHECK(*lo >= r_min * (1 - 1e-12));
  CHECK(*hi <= r_max * (1 + 1e-12));
  CHECK(*lo <= r_min * (1 + 0.02));
  CHECK(*hi >= r_high);
  CHECK(sum.coordination > 3.0); // a jammed packing (small grains are often rattlers)
  for (std::size_t i = 0; i < g.n_owned; ++i)
    CHECK(g.void_volume[i] > 0.0);
}

double normal_cdf(double z) {
  return 0.5 * std::erfc(-z / std::sqrt(2.0));
}

} // namespace

TEST_CASE("lognormal packing (ratio 4): porosity, radius range, volumes, distribution",
          "[polydisperse][verification]") {
  scene::SampleOptions o = base_options();
  auto& p = o.packing;
  p.n_grains = 400;
  p.distribution = "lognormal";
  p.radius_min = 0.25;
  p.radius_max = 1.0;
  p.lognormal_median = 0.5;
  p.lognormal_sigma = 0.35;
  p.porosity = 0.35;
  o.compaction.target_porosity = p.porosity;
  const scene::Sample s(MPI_COMM_SELF, o);
  REQUIRE(s.summary().n_grains == 400);
  // Clipped lognormal: atom Φ(z_min) at r_min and 1 − Φ(z_max) at r_max.
  auto z = [&](double r) { return std::log(r / p.lognormal_median) / p.lognormal_sigma; };
  auto cdf = [&](double r) { return r >= p.radius_max * (1 - 1e-12) ? 1.0 : normal_cdf(z(r)); };
  auto cdf_left = [&](double r) {
    return r <= p.radius_min * (1 + 1e-12) ? 0.0 : normal_cdf(z(r));
  };
  std::vector<double> radii;
  // r_high: 1 − F(0.95) ≈ 3 % of 400 grains lie above it.
  check_sample(s, p.porosity, p.radius_min, p.radius_max, 0.95, radii);
  const double d = ks_distance(radii, cdf, cdf_left);
  INFO("KS distance " << d);
  CHECK(d < 1.63 / std::sqrt(400.0));
}

TEST_CASE("sieve-curve packing (ratio 4): porosity, radius range, volumes, distribution",
          "[polydisperse][verification]") {
  // Cumulative mass fraction passing, diameters 0.5 .. 2.0.
  const std::vector<std::pair<double, double>> curve = {
      {0.5, 0.0}, {0.8, 0.25}, {1.2, 0.6}, {1.6, 0.85}, {2.0, 1.0}};
  const auto dir = std::filesystem::temp_directory_path() / "wetpack_test_polydisperse";
  std::filesystem::create_directories(dir);
  const auto path = dir / "sieve.csv";
  {
    std::ofstream out(path);
    out << "diameter,passing\n";
    for (const auto& [d, f] : curve)
      out << d << "," << f << "\n";
  }
  scene::SampleOptions o = base_options();
  auto& p = o.packing;
  p.n_grains = 500;
  p.distribution = "sieve";
  p.sieve_file = path.string();
  p.radius_min = 0.25; // half the curve's ends (what -packing_radius_min/max default to)
  p.radius_max = 1.0;
  p.porosity = 0.33;
  o.compaction.target_porosity = p.porosity;
  const scene::Sample s(MPI_COMM_SELF, o);
  REQUIRE(s.summary().n_grains == 500);
  // Number CDF in diameter: on a segment with mass slope m, dN ∝ m d⁻³ dd, so the number below
  // d within the segment is m (d0⁻² − d⁻²) / 2.
  std::vector<double> below(curve.size(), 0.0);
  auto piece = [&](std::size_t k, double d) {
    const auto [d0, f0] = curve[k - 1];
    const auto [d1, f1] = curve[k];
    return (f1 - f0) / (d1 - d0) * (1.0 / (d0 * d0) - 1.0 / (d * d)) / 2.0;
  };
  for (std::size_t k = 1; k < curve.size(); ++k)
    below[k] = below[k - 1] + piece(k, curve[k].first);
  auto cdf = [&](double r) {
    const double d = std::clamp(2.0 * r, curve.front().first, curve.back().first);
    std::size_t k = 1;
    while (k + 1 < curve.size() && curve[k].first < d)
      ++k;
    return (below[k - 1] + piece(k, d)) / below.back();
  };
  std::vector<double> radii;
  // r_high: about 2.5 % of the grains by number have d > 1.5.
  check_sample(s, p.porosity, p.radius_min, p.radius_max, 0.75, radii);
  const double d = ks_distance(radii, cdf, cdf);
  INFO("KS distance " << d);
  CHECK(d < 1.63 / std::sqrt(500.0));
  std::filesystem::remove_all(dir);
}
