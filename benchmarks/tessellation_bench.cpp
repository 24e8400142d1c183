// Tessellation throughput: radical Voronoi cells per second of geometry::tessellate (voro++)
// on a jittered cubic lattice of N = 20 k³ grains (box 2k × k × 10k, the column shape of
// MODEL.md §1), radii uniform in [0.475, 0.525] scaled to porosity ≈ 0.45 (small overlaps),
// distributed in z slabs by parallel::Decomposition with ghosts over the tessellation
// halo (4 largest diameters, as -tess_halo). Only tessellate() is timed (best of `reps`); a
// second timing runs the bare voro++ loop of the same container (compute_cell + neighbours +
// face areas): voro_share is its time over tessellate()'s, which cuts its cells itself (in a
// rank-independent order) with voro++'s cell class.
// Usage: wetpack_bench_tess [k=5] [reps=3]   (k = 5, 10, 20 gives N = 2500, 20000, 160000)
#include <petscsys.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <vector>
#include <voro++.hh>

#include "wetpack/core/error.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/parallel/decomposition.hpp"

using namespace wetpack;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// The voro++ work of tessellate() alone: container, cells, neighbours and face areas.
double bare_voro(const dem::Particles& p, const geometry::Box& box, double z0, double z1,
                 double r_max) {
  const double t0 = now();
  const char* env =
      std::getenv("WETPACK_BENCH_VORO_BLOCK"); // block side in 2 r_max (1 = as tessellate)
  const double block = 2.0 * r_max * (env ? std::atof(env) : 1.0);
  auto blocks = [&](double len) { return std::max(1, static_cast<int>(len / block)); };
  voro::container_poly con(0.0, box.length.x, 0.0, box.length.y, z0, z1, blocks(box.length.x),
                           blocks(box.length.y), blocks(z1 - z0), true, true, false, 8);
  for (std::size_t k = 0; k < p.size(); ++k) {
    Vec3 x = p.x[k];
    x.x -= box.length.x * std::floor(x.x / box.length.x);
    x.y -= box.length.y * std::floor(x.y / box.length.y);
    con.put(static_cast<int>(k), x.x, x.y, x.z, p.radius[k]);
  }
  voro::voronoicell_neighbor cell;
  voro::c_loop_all loop(con);
  std::vector<int> nb;
  std::vector<double> area;
  double sink = 0.0;
  if (loop.start())
    do {
      if (static_cast<std::size_t>(loop.pid()) >= p.n_owned)
        continue;
      if (con.compute_cell(cell, loop)) {
        cell.neighbors(nb);
        cell.face_areas(area);
        sink += cell.volume() + static_cast<double>(nb.size());
      }
    } while (loop.inc());
  const double t = now() - t0;
  return sink > 0.0 ? t : -t;
}

} // namespace

int main(int argc, char** argv) {
  PetscCall(PetscInitialize(&argc, &argv, nullptr, nullptr));
  MPI_Comm comm = PETSC_COMM_WORLD;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const int k = argc > 1 ? std::atoi(argv[1]) : 5;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 3;
  int status = 0;
  try {
    const int nx = 2 * k, ny = k, nz = 10 * k;
    const double a = 1.0, jitter = 0.05, porosity = 0.45;
    geometry::Box box;
    box.length = {nx * a, ny * a, nz * a};
    // Radii uniform in [0.475, 0.525] scaled so that 1 − N E[V] / V_box = porosity.
    const double r_lo = 0.475, r_hi = 0.525;
    const double mean_r3 = (std::pow(r_hi, 4) - std::pow(r_lo, 4)) / (4.0 * (r_hi - r_lo));
    const double scale =
        std::cbrt((1.0 - porosity) * a * a * a / (4.0 / 3.0 * std::numbers::pi * mean_r3));
    const double r_max = scale * r_hi, halo = 4.0 * 2.0 * r_max;
    parallel::Decomposition decomp(comm, box, halo);
    dem::Particles p;
    for (int iz = 0; iz < nz; ++iz) {
      for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
          const std::int64_t id = (static_cast<std::int64_t>(iz) * ny + iy) * nx + ix;
          std::uint64_t h = geometry::splitmix64(static_cast<std::uint64_t>(id) + 12345);
          Vec3 x{(ix + 0.5) * a, (iy + 0.5) * a, (iz + 0.5) * a};
          if (decomp.owner_of(x) != rank)
            continue;
          for (int d = 0; d < 3; ++d) {
            x[d] += jitter * (2.0 * geometry::unit_real(h) - 1.0);
            h = geometry::splitmix64(h);
          }
          const double r = scale * (r_lo + (r_hi - r_lo) * geometry::unit_real(h));
          p.push_back(id, box.wrap(x), {}, {}, r, 1.0);
        }
    }
    p.n_owned = p.size();
    decomp.migrate(p);
    decomp.build_ghosts(p, halo);
    const geometry::Subdomain extent = decomp.subdomain(halo);
    double best = 1e300, best_voro = 1e300;
    long long faces = 0;
    double vol = 0.0;
    for (int r = 0; r < reps; ++r) {
      MPI_Barrier(comm);
      const double t0 = now();
      const geometry::CellGraph g = geometry::tessellate(comm, p.view(), box, extent);
      const double t = now() - t0;
      double t_max = 0.0;
      MPI_Allreduce(&t, &t_max, 1, MPI_DOUBLE, MPI_MAX, comm);
      best = std::min(best, t_max);
      faces = static_cast<long long>(g.n_faces());
      vol = 0.0;
      for (std::size_t i = 0; i < g.n_owned; ++i)
        vol += g.volume[i];
      MPI_Barrier(comm);
      const double tv = std::abs(bare_voro(p, box, extent.lo.z - halo - 1e-9 * box.length.z,
                                           extent.hi.z + halo + 1e-9 * box.length.z, r_max));
      double tv_max = 0.0;
      MPI_Allreduce(&tv, &tv_max, 1, MPI_DOUBLE, MPI_MAX, comm);
      best_voro = std::min(best_voro, tv_max);
    }
    long long n_owned = static_cast<long long>(p.n_owned), n_total = 0, faces_total = 0, ghosts = 0,
              ghosts_max = 0;
    long long n_ghost = static_cast<long long>(p.size() - p.n_owned);
    MPI_Allreduce(&n_owned, &n_total, 1, MPI_LONG_LONG, MPI_SUM, comm);
    MPI_Allreduce(&faces, &faces_total, 1, MPI_LONG_LONG, MPI_SUM, comm);
    MPI_Allreduce(&n_ghost, &ghosts, 1, MPI_LONG_LONG, MPI_SUM, comm);
    MPI_Allreduce(&n_ghost, &ghosts_max, 1, MPI_LONG_LONG, MPI_MAX, comm);
    MPI_Allreduce(MPI_IN_PLACE, &vol, 1, MPI_DOUBLE, MPI_SUM, comm);
    if (rank == 0) {
      const double per_rank = static_cast<double>(n_total) / size / best;
      std::printf("grains %lld ranks %d box %.0f x %.0f x %.0f porosity %.3f halo %.3f ghosts %lld "
                  "faces/cell %.2f volume error %.1e\n",
                  n_total, size, box.length.x, box.length.y, box.length.z, porosity, halo, ghosts,
                  static_cast<double>(faces_total) / static_cast<double>(n_total),
                  std::abs(vol - box.volume()) / box.volume());
      std::printf("tessellate %.4f s (best of %d), voro++ loop alone %.4f s (%.0f %%)\n", best,
                  reps, best_voro, 100.0 * best_voro / best);
      std::printf(
          "RESULT N=%lld ranks=%d seconds=%.4f cells_per_s_per_rank=%.3e cells_per_s_total=%.3e "
          "voro_share=%.2f ghosts_per_rank=%lld\n",
          n_total, size, best, per_rank, static_cast<double>(n_total) / best, best_voro / best,
          ghosts_max);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wetpack_bench_tess: %s\n", e.what());
    status = 1;
  }
  PetscCall(PetscFinalize());
  return status;
}
