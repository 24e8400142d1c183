// Validation of a state snapshot given with -initial_state, in two parts. Before any packing
// work: schema, grain count, packing options, and every value the restart reads (finite, in
// range: water 0 < V < void volume, angles within the run's [θ_min, θ_max], time, Δt, phase,
// cycle, counters, the water balance V − V_0 = inflow). After the sample exists: the packing
// itself, by rank-independent hashes of (grain id, radius) and of the initial positions,
// which every snapshot stores (a coupled-mechanics run will take current positions from the
// snapshot, so the hash is of the initial ones).
#pragma once
#include <mpi.h>

#include <cstdint>
#include <string>

#include "wetpack/geometry/cell_graph.hpp"

namespace wetpack::scene {

/// What a state file must match, known from the options alone.
struct StateExpectation {
  std::string packing_key;    ///< this run's packing options ("" for an imported packing)
  std::int64_t n_grains = -1; ///< this run's grain count (-1: imported, known later)
  double theta_min = 0.0, theta_max = 0.0; ///< [rad] range over all runs of the scene
  std::string output_dir; ///< the run's output directory (the file must not lie in it)
  std::string options;    ///< this run's resolved options ("-name value" lines), or ""
  /// With J's formable pattern, this run's -bridge_formation_gap (a file made with a larger
  /// one may hold bridges outside the pattern: refused); < 0 otherwise.
  double formable_gap = -1.0;
};

/// The options whose values differ between two resolved-option texts ("-name value" lines),
/// as "-name A there, B here; ...", ignoring those that do not change the numbers of the
/// steps (output, restart, run length and cache options). Pure function.
std::string differing_options(const std::string& file_options, const std::string& run_options);

/// Checks state file `path` against `expect` and checks every value in it, reading it in
/// blocks spread over the ranks. InputError naming the file and the offending value (old
/// schema versions included). Warns (one line) when the file was made with other options
/// that change the numbers, so the continued run cannot repeat the original bit for bit.
/// Collective; needs no sample.
void check_state_file(MPI_Comm comm, const std::string& path, const StateExpectation& expect);

/// Rank-independent hashes of a sample: order-free sums (mod 2^64) of a mixed 64-bit hash
/// per grain of (id, radius bits) and of (id, position bits). Collective.
struct SampleHashes {
  std::uint64_t grains = 0, positions = 0;
};
SampleHashes sample_hashes(MPI_Comm comm, const geometry::CellGraph& graph);

/// Checks that state file `path` was made on this sample (hashes above). InputError. Collective.
void check_state_sample(MPI_Comm comm, const std::string& path, const geometry::CellGraph& graph);

} // namespace wetpack::scene
