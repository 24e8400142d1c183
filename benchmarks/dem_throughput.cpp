// DEM throughput benchmark: random insertion + compaction (growth to porosity 0.37, then
// frictional relaxation) of N dense Hertz spheres on one rank or more; prints particle-steps
// per second per rank for the whole protocol, then for the dense frictional phase alone: the
// compacted packing run for a fixed number of steps with friction, tangential springs and
// global damping (the relaxation's settings; its cost per step does not depend on the small
// residual velocities). Also prints a checksum of the compacted state (bits of x, v, ω, r
// in id order) so that two builds can be compared for bit-identical packings, and one of the
// state after the dense phase.
// Usage: dem_throughput [N=2500] [seed=1] [dense_steps=4000]. Box 10 x 5 x Lz with Lz from N
// (MODEL.md §1 shape, widened in y for large N).
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <numbers>
#include <vector>

#include "wetpack/dem/compaction.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {
/// FNV-1a over the bits of every owned grain's state, in id order, gathered to rank 0.
unsigned long long state_checksum(MPI_Comm comm, const Particles& p) {
  std::vector<double> mine;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    mine.push_back(static_cast<double>(p.id[i]));
    for (const Vec3* a : {&p.x[i], &p.v[i], &p.omega[i]})
      for (int c = 0; c < 3; ++c)
        mine.push_back((*a)[c]);
    mine.push_back(p.radius[i]);
  }
  int size = 1, rank = 0, n = static_cast<int>(mine.size());
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  std::vector<int> counts(size), displs(size, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  for (int k = 1; k < size; ++k)
    displs[k] = displs[k - 1] + counts[k - 1];
  std::vector<double> all(rank == 0 ? displs[size - 1] + counts[size - 1] : 0);
  MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0,
              comm);
  std::vector<std::size_t> order(all.size() / 11);
  for (std::size_t k = 0; k < order.size(); ++k)
    order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return all[11 * a] < all[11 * b]; });
  unsigned long long h = 0xcbf29ce484222325ULL;
  for (std::size_t k : order)
    for (int c = 0; c < 11; ++c) {
      unsigned long long bits;
      std::memcpy(&bits, &all[11 * k + c], sizeof bits);
      for (int b = 0; b < 8; ++b)
        h = (h ^ ((bits >> (8 * b)) & 0xff)) * 0x100000001b3ULL;
    }
  return h;
}
/// The force loop's pair-once counts, where the solver has them (a base build of an older
/// revision, compiled from this source by dem_throughput.sh, does not).
template <class Solver> void print_contact_counts(const Solver& solver) {
  if constexpr (requires { solver.contact_counts(); }) {
    const auto& cc = solver.contact_counts();
    std::printf("dense pair-once: %lld of %lld touching entries evaluated (%.1f %%, rank 0), "
                "%lld mirrors with their own spring, vector width %d\n",
                static_cast<long long>(cc.evaluated), static_cast<long long>(cc.touching),
                cc.touching > 0 ? 100.0 * cc.evaluated / cc.touching : 0.0,
                static_cast<long long>(cc.own_mirror_springs), solver.vector_width());
  }
}
} // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const long n = argc > 1 ? std::atol(argv[1]) : 2500;
  const unsigned long seed = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 1;
  const long dense_steps = argc > 3 ? std::atol(argv[3]) : 4000;
  InsertionParams ip;
  ip.n_grains = n;
  ip.seed = seed;
  ip.solid_fraction = 0.25;
  const double a = ip.radius_min, b = ip.radius_max;
  const double v_grain =
      4.0 / 3.0 * std::numbers::pi * (b * b * b * b - a * a * a * a) / (4 * (b - a));
  const double v_box = n * v_grain / (1.0 - 0.37);
  const double ly = n <= 2500 ? 5.0 : 5.0 * std::sqrt(n / 2500.0);
  const geometry::Box box{{10.0, ly, v_box / (10.0 * ly)}};
  try {
    parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.2);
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
    const unsigned long long checksum = state_checksum(MPI_COMM_WORLD, p);
    // Dense frictional phase alone: the compacted packing with the relaxation's settings.
    DemParams dense = dp;
    dense.dt = r.dt;
    DemSolver solver(box, decomp, dense);
    solver.set_friction(cp.friction);
    solver.setup(p);
    MPI_Barrier(MPI_COMM_WORLD);
    const auto t3 = std::chrono::steady_clock::now();
    const std::clock_t c3 = std::clock();
    solver.run(p, dense_steps);
    MPI_Barrier(MPI_COMM_WORLD);
    const double t_dense =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t3).count();
    const double cpu_dense = static_cast<double>(std::clock() - c3) / CLOCKS_PER_SEC;
    const DemStats ds = solver.stats(p);
    const unsigned long long dense_checksum = state_checksum(MPI_COMM_WORLD, p);
    if (rank == 0) {
      std::printf("grains %ld ranks %d box %.3f x %.3f x %.3f seed %lu\n", n, size, box.length.x,
                  box.length.y, box.length.z, seed);
      std::printf("insertion: s0 %.4f rounds %d, %.3f s\n", ins.radius_scale, ins.rounds, t_ins);
      std::printf("compaction: porosity %.5f Z %.3f Z(no rattlers) %.3f max overlap %.3e "
                  "KE/grain %.2e\n",
                  r.porosity, r.coordination, r.coordination_no_rattlers, r.max_overlap,
                  r.ke_per_grain);
      std::printf("steps growth %ld relax %ld dt %.4g time %.1f wall %.2f s cpu(rank 0) %.2f s\n",
                  static_cast<long>(r.steps_growth), static_cast<long>(r.steps_relax), r.dt, r.time,
                  t_dem, cpu);
      std::printf("throughput %.3e particle-steps/s per rank (wall), %.3e (cpu)\n",
                  n * steps / t_dem / size, n * steps / cpu / size);
      std::printf("checksum %016llx\n", checksum);
      std::printf(
          "dense frictional phase: %ld steps, contacts/grain %.3f, %.2f s wall, %.2f s cpu\n",
          dense_steps, ds.coordination, t_dense, cpu_dense);
      std::printf("dense throughput %.3e particle-steps/s per rank (wall), %.3e (cpu)\n",
                  n * dense_steps / t_dense / size, n * dense_steps / cpu_dense / size);
      std::printf("dense checksum %016llx\n", dense_checksum);
      print_contact_counts(solver);
    }
  } catch (const std::exception& e) {
    if (rank == 0)
      std::fprintf(stderr, "error: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Finalize();
  return 0;
}
