// DEM throughput benchmark: random insertion + compaction (growth to porosity 0.37, then
// frictional relaxation) of N dense Hertz spheres on one rank or more; prints particle-steps
// per second per rank for the whole protocol and for the dense relaxation phase alone.
// Usage: dem_throughput [N=2500] [seed=1]. Box 10 x 5 x Lz with Lz from N (MODEL.md §1 shape,
// widened in y for large N).
#include <mpi.h>

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "wetpack/dem/compaction.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const long n = argc > 1 ? std::atol(argv[1]) : 2500;
  const unsigned long seed = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 1;
  InsertionParams ip;
  ip.n_grains = n;
  ip.seed = seed;
  ip.solid_fraction = 0.25;
  const double a = ip.radius_min, b = ip.radius_max;
  const double v_grain = 4.0 / 3.0 * std::numbers::pi * (b * b * b * b - a * a * a * a) / (4 * (b - a));
  const double v_box = n * v_grain / (1.0 - 0.37);
  const double ly = n <= 2500 ? 5.0 : 5.0 * std::sqrt(n / 2500.0);
  const geometry::Box box{{10.0, ly, v_box / (10.0 * ly)}};
  try {
    parallel::SlabDecomposition decomp(MPI_COMM_WORLD, box, 1.2);
    Particles p;
    const auto t0 = std::chrono::steady_clock::now();
    const InsertionResult ins = random_insertion(ip, decomp, p);
    const auto t1 = std::chrono::steady_clock::now();
    const std::clock_t c1 = std::clock();
    DemParams dp;
    dp.global_damping = 0.1;
    CompactionParams cp;
    cp.initial_radius_scale = ins.radius_scale;
    const CompactionReport r = compact(p, decomp, dp, cp);
    const auto t2 = std::chrono::steady_clock::now();
    const double cpu = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
    const double t_ins = std::chrono::duration<double>(t1 - t0).count();
    const double t_dem = std::chrono::duration<double>(t2 - t1).count();
    const double steps = static_cast<double>(r.steps_growth + r.steps_relax);
    if (rank == 0) {
      std::printf("grains %ld ranks %d box %.3f x %.3f x %.3f seed %lu\n", n, size, box.length.x,
                  box.length.y, box.length.z, seed);
      std::printf("insertion: s0 %.4f rounds %d, %.3f s\n", ins.radius_scale, ins.rounds, t_ins);
      std::printf("compaction: porosity %.5f Z %.3f Z(no rattlers) %.3f max overlap %.3e "
                  "KE/grain %.2e\n", r.porosity, r.coordination, r.coordination_no_rattlers,
                  r.max_overlap, r.ke_per_grain);
      std::printf("steps growth %ld relax %ld dt %.4g time %.1f wall %.2f s cpu(rank 0) %.2f s\n",
                  static_cast<long>(r.steps_growth), static_cast<long>(r.steps_relax), r.dt,
                  r.time, t_dem, cpu);
      std::printf("throughput %.3e particle-steps/s per rank (wall), %.3e (cpu)\n",
                  n * steps / t_dem / size, n * steps / cpu / size);
    }
  } catch (const std::exception& e) {
    if (rank == 0) std::fprintf(stderr, "error: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Finalize();
  return 0;
}
