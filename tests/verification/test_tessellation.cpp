// Verification of the radical Voronoi tessellation and the cell graph (MODEL.md §1):
// volumes add up to the box, faces are symmetric, grain + void = cell; the imported authors'
// packing (skipped when ../shared is absent) and the 2500-grain DEM packing.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <numbers>

#include "support/test_graphs.hpp"
#include "wetpack/dem/compaction.hpp"
#include "wetpack/dem/insertion.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/parallel/decomposition.hpp"

using namespace wetpack;

namespace {

void check_graph(const geometry::CellGraph& g, const geometry::Box& box) {
  double total = 0.0;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    total += g.volume[i];
    CHECK(g.grain_volume[i] + g.void_volume[i] == Approx(g.volume[i]).epsilon(1e-14));
    CHECK(g.void_volume[i] > 0.0);
  }
  CHECK(std::abs(total - box.volume()) / box.volume() < 1e-12);
  // Symmetry: face (i→j) and (j→i) have the same area and distance.
  std::map<std::pair<std::int64_t, std::int64_t>, std::pair<double, double>> faces;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
      faces[{g.gid[i], g.gid[g.face_cell[f]]}] = {g.face_area[f], g.face_distance[f]};
  int asymmetric = 0;
  double worst = 0.0;
  for (const auto& [key, value] : faces) {
    auto it = faces.find({key.second, key.first});
    if (it == faces.end()) {
      ++asymmetric;
      continue;
    }
    worst =
        std::max(worst, std::abs(it->second.first - value.first) / std::max(value.first, 1e-300));
    CHECK(it->second.second == Approx(value.second).epsilon(1e-12));
  }
  CHECK(asymmetric == 0);
  CHECK(worst < 1e-9);
}

} // namespace

TEST_CASE("tessellation of a jittered lattice: volumes, symmetry, grain + void = cell",
          "[tessellation][verification]") {
  geometry::Box box;
  auto g = test::lattice_graph(5, 4, 8, 3, box, 1.06, 0.03);
  REQUIRE(g.n_owned == 160);
  check_graph(g, box);
  // Overlap caps: with spacing below 2R the grain volume is less than the sphere.
  geometry::Box box2;
  auto g2 = test::lattice_graph(4, 4, 4, 5, box2, 0.98, 0.0);
  check_graph(g2, box2);
  double caps = 0.0;
  for (std::size_t i = 0; i < g2.n_owned; ++i)
    caps += 4.0 / 3.0 * std::numbers::pi * std::pow(g2.radius[i], 3) - g2.grain_volume[i];
  CHECK(caps > 0.0);
  CHECK(!g2.boundary.at("top").empty());
  CHECK(!g2.boundary.at("bottom").empty());
}

TEST_CASE("a box two grains wide: voro++ computes the cells and a second face to one grain is "
          "refused",
          "[tessellation][verification]") {
  // Two images of each neighbour lie within the search radius (about 1.8 here, box side 2.12),
  // so the cell is left to voro++, whose cell meets the neighbour's two images through two
  // faces; build_faces refuses that (a box side under 4 diameters).
  geometry::Box box;
  CHECK_THROWS_WITH(test::lattice_graph(2, 2, 6, 3, box, 1.06, 0.03),
                    Catch::Matchers::Contains("through two faces"));
  // Three grains wide (3.18): one image each within the search radius, the cut is wetpack's.
  geometry::Box box3;
  check_graph(test::lattice_graph(3, 3, 6, 3, box3, 1.06, 0.03), box3);
}

TEST_CASE("radical cap volume: closed forms", "[tessellation][unit]") {
  CHECK(geometry::radical_cap_volume(0.5, 0.5, 1.2) == 0.0);
  // Equal spheres at distance ℓ: the plane is halfway, h = R − ℓ/2.
  const double R = 0.5, ell = 0.9, h = R - ell / 2;
  CHECK(geometry::radical_cap_volume(R, R, ell) ==
        Approx(std::numbers::pi * h * h * (3 * R - h) / 3).epsilon(1e-14));
  // The two caps of unequal spheres are the two halves of the lens: their sum is the lens volume.
  const double r1 = 0.5, r2 = 0.3, d = 0.7;
  const double lens = std::numbers::pi * std::pow(r1 + r2 - d, 2) *
                      (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) /
                      (12 * d);
  CHECK(geometry::radical_cap_volume(r1, r2, d) + geometry::radical_cap_volume(r2, r1, d) ==
        Approx(lens).epsilon(1e-12));
}

TEST_CASE("size ratio 10: tessellation of a bidisperse random packing stays exact",
          "[tessellation][verification]") {
  // Large grains (R = 1) and small ones (R = 0.1) inserted without overlap.
  geometry::Box box;
  box.length = {9.0, 9.0, 16.0};
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  dem::Particles p;
  std::vector<std::pair<Vec3, double>> placed;
  auto try_put = [&](double r) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      Vec3 x{u(rng) * box.length.x, u(rng) * box.length.y, u(rng) * box.length.z};
      bool ok = true;
      for (const auto& [y, ry] : placed)
        if (norm(box.minimum_image(x - y)) < r + ry) {
          ok = false;
          break;
        }
      if (ok) {
        placed.push_back({x, r});
        return;
      }
    }
  };
  for (int k = 0; k < 60; ++k)
    try_put(1.0);
  for (int k = 0; k < 3000; ++k)
    try_put(0.1);
  for (std::size_t k = 0; k < placed.size(); ++k)
    p.push_back(static_cast<std::int64_t>(k), placed[k].first, {}, {}, placed[k].second, 1.0);
  p.n_owned = p.size();
  const double halo = 8.0;
  test::add_z_images(p, box, halo);
  auto g = geometry::tessellate(MPI_COMM_SELF, p.view(), box, geometry::whole_box(box, halo));
  check_graph(g, box);
}

TEST_CASE("the authors' packing imports and tessellates (skipped without ../shared)",
          "[tessellation][verification][shared]") {
  const char* dir = std::getenv("WETPACK_SHARED_DIR");
  const std::string path = std::string(dir ? dir : "../shared") + "/data/column2500.csv";
  if (!std::filesystem::exists(path)) {
    // ctest reports the case as skipped (SKIP_REGULAR_EXPRESSION "SKIPPED:" in
    // tests/CMakeLists.txt).
    std::cout << "SKIPPED: " << path << " not found" << std::endl;
    return;
  }
  geometry::Box box;
  std::int64_t n = 0;
  auto grains = geometry::read_packing_csv(path, box, n, [](double) { return true; });
  REQUIRE(n == 2500);
  dem::Particles p;
  for (const auto& gr : grains)
    p.push_back(gr.id, gr.x, {}, {}, gr.radius, 1.0);
  p.n_owned = p.size();
  const double halo = 4.5;
  test::add_z_images(p, box, halo);
  auto g = geometry::tessellate(MPI_COMM_SELF, p.view(), box, geometry::whole_box(box, halo));
  check_graph(g, box);
  // MODEL.md §2: the 0.2 min(R) gap rule gives exactly 10 944 candidate bridges on this packing.
  int pairs = 0;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      const double rj = g.radius[g.face_cell[f]];
      if (g.gid[i] < g.gid[g.face_cell[f]] &&
          g.face_distance[f] - g.radius[i] - rj <= 0.2 * std::min(g.radius[i], rj))
        ++pairs;
    }
  CHECK(pairs == 10944);
}

TEST_CASE("the 2500-grain DEM packing reaches porosity 0.37 +- 0.003",
          "[dem][verification][slow]") {
  geometry::PackingParams pp;
  const double a = pp.radius_min, b = pp.radius_max;
  const double solid =
      2500 * 4.0 / 3.0 * std::numbers::pi * (std::pow(b, 4) - std::pow(a, 4)) / (4 * (b - a));
  geometry::Box box = geometry::box_for_porosity(solid, 0.37, pp.aspect);
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 4.2);
  dem::InsertionParams ins;
  ins.solid_fraction = 0.24;
  dem::Particles p;
  const dem::InsertionResult inserted = dem::random_insertion(ins, decomp, p);
  dem::DemParams dp;
  dp.global_damping = 0.1;
  dem::CompactionParams cp;
  cp.growth_rate = 2e-3;
  // The radii grow from the scale the insertion placed them at, as Sample::generate does
  // (without it the grains start at full size, overlapping by far more than a packing may).
  cp.initial_radius_scale = inserted.radius_scale;
  const auto rep = dem::compact(p, decomp, dp, cp);
  double vs = 0.0;
  for (std::size_t k = 0; k < p.n_owned; ++k)
    vs += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[k], 3);
  CHECK(std::abs(1.0 - vs / box.volume() - 0.37) <= 0.003);
  CHECK(rep.ke_per_grain < 1e-9);
  CHECK(rep.coordination > 4.0);
  INFO("coordination " << rep.coordination);
  // Porosities that can fail: the Voronoi porosity Σ V_void / Σ V_cell (cells clip the part of
  // a grain outside its own cell) within ±0.003 of the target, and the porosity of every
  // z-slab about 4 diameters thick within ±0.02 of the mean (no layering from insertion or
  // growth along z).
  p.clear_ghosts(); // the compaction's ghosts; the z images are added as the test does
  const double halo = 4.5;
  test::add_z_images(p, box, halo);
  const auto g = geometry::tessellate(MPI_COMM_SELF, p.view(), box, geometry::whole_box(box, halo));
  const int n_slabs = static_cast<int>(box.length.z / 4.0);
  std::vector<double> slab_void(n_slabs, 0.0), slab_cell(n_slabs, 0.0);
  double sum_void = 0.0, sum_cell = 0.0;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    sum_void += g.void_volume[i];
    sum_cell += g.volume[i];
    const int s = std::min(n_slabs - 1, static_cast<int>(g.centre[i].z / box.length.z * n_slabs));
    slab_void[s] += g.void_volume[i];
    slab_cell[s] += g.volume[i];
  }
  const double voronoi_porosity = sum_void / sum_cell;
  INFO("Voronoi porosity " << voronoi_porosity);
  CHECK(std::abs(voronoi_porosity - 0.37) <= 0.003);
  for (int s = 0; s < n_slabs; ++s) {
    INFO("slab " << s << " porosity " << slab_void[s] / slab_cell[s]);
    CHECK(std::abs(slab_void[s] / slab_cell[s] - voronoi_porosity) <= 0.02);
  }
}
