// The dry sample: grains of a dense periodic packing made by our DEM (or imported, or reused
// from the packing cache), each in its radical Voronoi cell, owned by ranks by z slabs.
// The grains (DEM state) and the cell graph are separate owners joined by grain ids, so the
// water state can sit on the graph while a DEM sub-cycles the grains later.
#pragma once
#include <mpi.h>

#include <memory>
#include <string>
#include <vector>

#include "wetpack/core/options.hpp"
#include "wetpack/dem/compaction.hpp"
#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/dem/tiling.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/geometry/packing_import.hpp"
#include "wetpack/io/hdf5_file.hpp"
#include "wetpack/parallel/decomposition.hpp"

namespace wetpack::scene {

/// A packing file read and checked when the options are read: this rank's slab of it.
struct ImportedPacking {
  geometry::Box box;
  std::int64_t n_total = 0;                     ///< grains in the file
  std::vector<geometry::ImportedGrain> mine;    ///< grains of this rank's slab
  double radius_max = 0.0, mean_diameter = 0.0; ///< over the whole file
};

/// Reads `path` (CSV, LAMMPS dump or x y z r: geometry/packing_import.hpp) keeping this rank's
/// reading slab in z, and refuses with one InputError, agreed on every rank, what the sample could
/// not use: a malformed row, a bad grain or overlap (geometry::validate_imported_packing), a box
/// under 4 mean diameters, or a box the rank grid `grid` (automatic: parallel::choose_grid)
/// cannot decompose with the tessellation halo (`tess_halo` largest diameters). Collective.
ImportedPacking read_imported_packing(MPI_Comm comm, const std::string& path,
                                      const geometry::PackingFormatOptions& formats,
                                      double overlap_tolerance, double tess_halo,
                                      const parallel::RankGrid& grid = {});

struct SampleOptions {
  geometry::PackingParams packing;
  dem::DemParams dem;
  dem::CompactionParams compaction;
  double tess_halo = 2.0;  ///< first tessellation ghost halo, in largest diameters
  parallel::RankGrid grid; ///< -decomp_grid (automatic: parallel::choose_grid)
  bool cache = true;       ///< reuse a packing generated before with the same options
  std::string cache_dir = "out/packings";
  std::string export_csv; ///< write the packing to this file (format: formats.export_format)
  geometry::PackingFormatOptions formats; ///< import/export formats and the box of an xyzr file
  double overlap_tolerance = geometry::kDefaultOverlapTolerance; ///< imported packings, × min(R)
  std::shared_ptr<const ImportedPacking> imported; ///< -packing_file, read by read_sample_options
  dem::TileCounts tiles;                           ///< -packing_tile: copies along x, y, z
  double tile_relax_scale =
      0.0;                 ///< -packing_tile_relax: regrow from this radius scale (0: exact copies)
  double tile_speed = 0.1; ///< -packing_tile_speed: random speed before regrowing [length/time]
  std::string cache_key;   ///< the options that define the untiled packing (cache key)
  std::string options_key; ///< the options that define the packing: cache_key + tiling
};

/// Reads -packing_*, -dem_*, -tess_* options (validated). Before any work it also refuses,
/// with one InputError agreed on every rank of PETSC_COMM_WORLD, a -packing_export whose
/// directory is missing or not writable or whose regular file exists, and a -packing_n whose
/// estimated memory (kBytesPerGrain) exceeds the memory available on a node.
SampleOptions read_sample_options(OptionReader& opts);

/// Peak resident memory of a scan run per grain [bytes], with a margin: the scaling study
/// (benchmarks/scaling.py, 24 Dec) measures 8.2 kB per added grain on one rank (the 1.28M-grain
/// run 10.06 GB, its full 0.1–0.9 loop 10.7 GB: this estimate gives 12.8 GB) and 8.7–9.4 kB per
/// grain in all on two ranks; runs with moving grains keep J's full pattern (71 instead of 41
/// entries per row in J and its factor, about 0.7 kB more). It was 11 700 before the
/// eleventh session's memory work and 8130 from untiled runs of an older build, which
/// underestimated large runs. Generating the packing alone (-run dry) needs about a quarter.
inline constexpr double kBytesPerGrain = 10000.0;
/// The fixed part of that fit: memory of one rank before its grains (PETSc, MPI, HDF5) [bytes].
inline constexpr double kBytesPerRank = 51.0e6;

/// Estimated peak memory [bytes] of `n_grains` grains spread over `ranks` ranks, of which
/// `ranks_here` share a node. Pure function.
double estimated_memory(std::int64_t n_grains, int ranks, int ranks_here);

/// Memory this process may still use [bytes]: MemAvailable of /proc/meminfo, lowered by a
/// cgroup limit when one is set; 0 when unknown.
double available_memory();

/// What the set-up did, for the log and the tests.
struct SampleSummary {
  std::int64_t n_grains = 0, n_faces = 0;
  double porosity_nominal = 0.0; ///< 1 − Σ 4/3πR³ / V_box
  double porosity_cells = 0.0;   ///< Σ V_void / Σ V_cell (overlap caps removed)
  double coordination = 0.0;
  double mean_diameter = 0.0;
  double box_volume = 0.0, cell_volume_sum = 0.0;
  std::string origin;     ///< generated | cache | imported
  std::int64_t tiles = 1; ///< copies of that packing (-packing_tile)
  int quenches = 0;       ///< kinetic quenches of the relaxations (compaction.hpp)
  std::int64_t dem_steps = 0;
  double seconds_packing = 0.0, seconds_tessellation = 0.0;
  double tess_halo = 0.0; ///< ghost halo of the last tessellation [length] (grown if it had to)
  std::string rank_grid;  ///< the decomposition's rank grid, "px x py x pz"
};

class Sample {
public:
  /// Builds the packing (cache, import or DEM) and tessellates it. Collective.
  Sample(MPI_Comm comm, const SampleOptions& options);

  const geometry::Box& box() const { return box_; }
  /// The current cell graph. tessellate() makes a new one and never changes this one, so a
  /// holder of graph_ptr() (FlowProblem) keeps a valid graph until it is rebound. Only its
  /// face distances and normals change, through graph_for_motion() (the coupled mechanics
  /// moves them with the grains between tessellations).
  const geometry::CellGraph& graph() const { return *graph_; }
  /// The current graph, for the coupled mechanics to set its face distances and normals from
  /// the grains' current positions (FlowProblem::refresh_face_geometry afterwards); nothing
  /// else of it may change.
  geometry::CellGraph& graph_for_motion() { return *graph_; }
  std::shared_ptr<const geometry::CellGraph> graph_ptr() const { return graph_; }
  const dem::Particles& grains() const { return grains_; }
  /// The grains for the coupled mechanics, which moves them; tessellate() afterwards before
  /// the cell graph is used again.
  dem::Particles& grains_for_motion() { return grains_; }
  /// Takes the box of a stress-controlled run (the decomposition was changed with it by the
  /// DEM); the next tessellate() uses it.
  void set_box(const geometry::Box& box) { box_ = box; }
  /// The options the sample was built with (DEM contact parameters for the mechanics).
  const SampleOptions& options() const { return options_; }
  const SampleSummary& summary() const { return summary_; }
  /// The options that define the packing (cache key; also stored in state snapshots).
  const std::string& packing_key() const { return options_.options_key; }
  parallel::Decomposition& decomposition() { return *decomp_; }

  /// Re-tessellates the owned grains (after grains moved) into a new graph; rebind the
  /// transport to graph_ptr() afterwards (FlowProblem::rebind). Collective.
  void tessellate();

  /// Writes /grains, /cells and /faces of the dry sample into `file`. Collective.
  void write(io::H5File& file) const;

  /// Writes the owned grains as a packing file in `options.formats.export_format` (by the
  /// extension when "auto"): CSV, LAMMPS dump or x y z r, all importable. Collective.
  void export_csv(const std::string& path, bool overwrite) const;

private:
  void generate(const SampleOptions& o);
  void import_csv(const std::string& path);
  bool load_cache(const std::string& path);
  /// Makes the packing just generated what load_cache would read from its file. Collective.
  void adopt_as_cached();
  bool load_cache_or_warn(const std::string& path); ///< a corrupt cache file is a miss
  void save_cache(const std::string& path) const;
  void tile(const SampleOptions& o); ///< -packing_tile (and -packing_tile_relax)
  /// After a loose packing jammed early: scales the packing back to the drawn radii.
  void keep_drawn_radii(const dem::CompactionReport& rep);

  MPI_Comm comm_;
  SampleOptions options_;
  geometry::Box box_;
  std::unique_ptr<parallel::Decomposition> decomp_;
  dem::Particles grains_; ///< owned grains (+ ghosts while tessellating)
  std::shared_ptr<geometry::CellGraph> graph_;
  SampleSummary summary_;
};

} // namespace wetpack::scene
