// Packing set-up: the options that describe a dry sample, grain-size distributions, the box
// sized for a target porosity, and import of `x,y,z,radius` CSV packings (MODEL.md §1, §6).
#pragma once
#include <mpi.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "wetpack/core/hash.hpp"
#include "wetpack/core/options.hpp"
#include "wetpack/geometry/box.hpp"

namespace wetpack::geometry {

/// What the user asked for. Lengths in the paper's units (mean diameter ≈ 1).
struct PackingParams {
  std::int64_t n_grains = 2500;
  std::string distribution = "uniform";                 ///< uniform | lognormal | sieve
  double radius_min = 0.475, radius_max = 0.525;        ///< sieve: default half the curve's ends
  double lognormal_median = 0.5, lognormal_sigma = 0.2; ///< of the radius; clipped to [min,max]
  std::string sieve_file;        ///< CSV "diameter,passing_fraction" (cumulative by mass)
  double porosity = 0.37;        ///< target 1 − ΣV_grain / V_box
  Vec3 aspect{2.0, 1.0, 8.3333}; ///< x : y : z box shape
  std::uint64_t seed = 1;
  std::string import_file;                ///< CSV or HDF5 packing to import instead of generating
  double insertion_solid_fraction = 0.24; ///< solid fraction of the random insertion
};

/// Reads and validates the packing options (throws InputError naming the option).
PackingParams read_packing_params(OptionReader& opts);

/// Radius of grain `id` drawn from the distribution with a counter-based generator, so any
/// rank can draw the radius of any grain without drawing the others. `cdf` holds the sieve
/// table (diameter, fraction) when the distribution is "sieve".
double grain_radius(const PackingParams& p, std::int64_t id,
                    const std::vector<std::pair<double, double>>& sieve);

/// The same draw from a given hash (grain_radius hashes (seed, id) into `hash`): a pure function
/// of its arguments, usable as a dem::RadiusSampler. Lognormal radii are clipped to
/// [radius_min, radius_max]; sieve radii are drawn by number (mass fraction / d³) and clipped.
double radius_from_hash(const PackingParams& p, std::uint64_t hash,
                        const std::vector<std::pair<double, double>>& sieve);

/// Reads a sieve curve CSV ("diameter,passing" with passing rising from 0 to 1).
std::vector<std::pair<double, double>> read_sieve_curve(const std::string& path);

/// Box of the requested aspect whose volume makes 1 − solid_volume / V equal the porosity.
Box box_for_porosity(double solid_volume, double porosity, const Vec3& aspect);

/// Checks that every box side is at least 4 mean diameters (InputError otherwise).
void check_box_size(const Box& box, double mean_diameter, const std::string& what);

/// The counter-based random source of the set-up (core/hash.hpp).
using wetpack::splitmix64;
using wetpack::unit_real;

/// A grain read from a file: id is its 0-based row in the file, line its 1-based line in the
/// file (0 when unknown), used by error messages.
struct ImportedGrain {
  std::int64_t id;
  Vec3 x;
  double radius;
  std::int64_t line = 0;
};

/// Largest overlap R_i + R_j − |x_i − x_j| allowed between two imported grains, as a fraction of
/// the smaller radius (default of -packing_overlap_tol). DEM packings overlap far less: 0.7 %
/// in the authors' column2500.csv, at most 1.4 % in wetpack's own (README, packing-file checks).
inline constexpr double kDefaultOverlapTolerance = 0.05;

/// Checks a packing an importer has read (any format), so every importer refuses the same
/// mistakes with one message naming `path` and the grain's line: a non-finite coordinate or
/// radius, a radius that is not positive, a grain whose diameter exceeds half the smallest box
/// side, and two grains overlapping by more than `overlap_tolerance` × the smaller radius (a
/// duplicated row, a wrong unit or column). `grains` are the grains this rank read: those whose
/// wrapped z lies in its reading slab [r Lz/P, (r+1) Lz/P) (the reader's own partition; the
/// sample redistributes them to the rank grid afterwards),
/// positions wrapped into the box. Pairs across slab faces are found through a band of 2 R_max
/// exchanged with the neighbouring ranks; the search is a cell list (O(N) time and memory).
/// Collective on `comm`: every rank throws the same InputError or none does.
void validate_imported_packing(MPI_Comm comm, const Box& box,
                               const std::vector<ImportedGrain>& grains, const std::string& path,
                               double overlap_tolerance = kDefaultOverlapTolerance);

/// This rank's whole lines of the bytes [begin, size) of `path`: those that start in its 1/P
/// share of the bytes (a line belongs to the share its first byte lies in). Returns the text and
/// sets `first` to its offset in the file.
std::string read_my_lines(const std::string& path, std::uint64_t begin, std::uint64_t size,
                          int rank, int ranks, std::uint64_t& first);

/// One line of a packing file's rows (newline and a trailing '\r' removed) into a grain's
/// centre (wrapped into the box) and radius, or `skip` set (a blank or comment line): "" or the
/// problem, without the "path:line: " prefix.
using RowParser =
    std::function<std::string(const std::string& line, bool& skip, Vec3& x, double& radius)>;

/// The rows of `path` from byte `data_begin` on (after `header_lines` lines), read in parallel:
/// each rank of `comm` parses the whole lines that start in its 1/P of those bytes with
/// `parse`, and sends each grain to the rank `owner(z)` (none if outside [0, P)); it returns
/// the grains it was sent, in row order. A grain's id is its row among the grain rows, its line
/// the file's line (scans of the counts before it), so no rank reads or stores O(N) data. The
/// first problem in the file is thrown on every rank (InputError naming the file and line).
/// Collective on `comm`.
std::vector<ImportedGrain> read_rows_parallel(MPI_Comm comm, const std::string& path,
                                              std::uint64_t data_begin, std::int64_t header_lines,
                                              const RowParser& parse, std::int64_t& n_total,
                                              const std::function<int(double)>& owner);

/// Reads an `x,y,z,radius` CSV whose first line is `# box LX LY LZ ...`. Each rank of `comm`
/// reads the head and the whole lines that start in its 1/P of the data bytes, and sends each
/// grain to the rank `owner(z)` (none if outside [0, P)); it returns the grains it was sent, in
/// row order. A grain's id is its row in the file (scans of the counts before it), so no rank
/// reads or stores O(N) data. Comment lines among the rows
/// are skipped. Errors name the file and line: missing file, malformed row, a value that is
/// not a finite number, a radius that is not positive, grain outside the box; the first in
/// the file is reported, on every rank. Each grain keeps its line number for
/// validate_imported_packing. Collective on `comm`.
std::vector<ImportedGrain> read_packing_csv(MPI_Comm comm, const std::string& path, Box& box,
                                            std::int64_t& n_total,
                                            const std::function<int(double)>& owner);
/// The same on one process: the whole file, the grains with `keep(z)` true.
std::vector<ImportedGrain> read_packing_csv(const std::string& path, Box& box,
                                            std::int64_t& n_total,
                                            const std::function<bool(double)>& keep);

/// Writes owned grains as CSV in the same format, gathered in rank order through rank 0's
/// file one rank at a time, into "<path>.tmp" renamed onto `path` when complete (a device or
/// FIFO such as /dev/null is written directly). Refuses to overwrite a regular file unless
/// `overwrite` (InputError). A failed write on any rank (e.g. a full disk) ends in the same
/// RunError on every rank naming the file and errno's text, and leaves no temporary file.
/// Collective.
void write_packing_csv(MPI_Comm comm, const std::string& path, const Box& box,
                       const std::vector<ImportedGrain>& owned, bool overwrite);

} // namespace wetpack::geometry
