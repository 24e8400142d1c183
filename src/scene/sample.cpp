// Dry-sample set-up: packing cache, file import (CSV, LAMMPS dump, x y z r) or DEM generation
// (random insertion, growth, frictional relaxation), then the radical Voronoi tessellation of
// the owned grains.
#include "wetpack/scene/sample.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/sphere.hpp"
#include "wetpack/dem/insertion.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/io/xdmf.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::scene {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string hex16(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::uint64_t hash_string(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL; // FNV-1a
  for (unsigned char c : s)
    h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

/// Why the packing cannot be exported to `path` ("" if it can): its directory must exist and
/// be writable; an existing regular file is not replaced; a device or FIFO is written in place.
std::string export_path_problem(const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty())
    return {};
  std::error_code ec;
  const auto status = fs::status(path, ec);
  const std::string what = path + ": cannot write the packing (option -packing_export): ";
  if (fs::is_directory(status))
    return what + "it is a directory";
  if (fs::is_regular_file(status))
    return path + ": exists; refusing to overwrite it (option -packing_export)";
  if (fs::exists(status))
    return {};
  const fs::path dir =
      fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  if (!fs::is_directory(dir, ec))
    return what + "directory " + dir.string() + " does not exist";
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    return what + "directory " + dir.string() + " is not writable (" + std::strerror(errno) + ")";
  return {};
}

std::string gigabytes(double bytes) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f GB", bytes / 1e9);
  return b;
}

/// Refuses a generated packing whose estimated memory exceeds what a node has available.
/// Collective on `comm`.
void check_memory(MPI_Comm comm, std::int64_t n_grains) {
  int size = 1, here = 1;
  MPI_Comm_size(comm, &size);
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &here);
  MPI_Comm_free(&node);
  const double need = estimated_memory(n_grains, size, here);
  const double have = available_memory();
  std::string problem;
  if (have > 0.0 && need > have) {
    const double per_rank = kBytesPerGrain / size * here;
    const double fit = std::max(0.0, (have - here * kBytesPerRank) / per_rank);
    char line[400];
    std::snprintf(
        line, sizeof line,
        "option -packing_n %lld: the run needs about %s on this node (%.0f bytes per grain, "
        "estimated, on %d of %d ranks) but only %s is available; use at most about %.3g "
        "grains here, or more nodes",
        static_cast<long long>(n_grains), gigabytes(need).c_str(), kBytesPerGrain, here, size,
        gigabytes(have).c_str(), std::floor(fit));
    problem = line;
  }
  require_collective(comm, problem.empty(), problem);
}

} // namespace

double estimated_memory(std::int64_t n_grains, int ranks, int ranks_here) {
  return kBytesPerGrain * static_cast<double>(n_grains) / ranks * ranks_here +
         kBytesPerRank * ranks_here;
}

double available_memory() {
  double have = 0.0;
  std::ifstream meminfo("/proc/meminfo");
  std::string line;
  while (std::getline(meminfo, line))
    if (line.rfind("MemAvailable:", 0) == 0)
      have = std::atof(line.c_str() + 13) * 1024.0; // kB
  // A container's limit (cgroup v2, then v1) may be far below the machine's memory.
  for (const auto& [limit_file, usage_file] :
       {std::pair{"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"},
        std::pair{"/sys/fs/cgroup/memory/memory.limit_in_bytes",
                  "/sys/fs/cgroup/memory/memory.usage_in_bytes"}}) {
    std::ifstream lf(limit_file), uf(usage_file);
    double limit = 0.0, usage = 0.0;
    if (lf >> limit && uf >> usage && limit > 0.0 && limit < 1e18) {
      have = have > 0.0 ? std::min(have, limit - usage) : limit - usage;
      break;
    }
  }
  return std::max(have, 0.0);
}

namespace {

/// The -dem_* and -packing_protocol options (DEM section of -help).
void read_dem_options(OptionReader& opts, SampleOptions& o) {
  opts.section("DEM");
  auto& c = o.dem.contact;
  c.grain_modulus = opts.real("dem_modulus", 1000.0, "stress", "E/(1-nu^2) of a grain (Table 1)",
                              Range::positive());
  c.poisson =
      opts.real("dem_poisson", 0.3, "", "Poisson ratio (shear modulus of the Rayleigh time)",
                Range{-1.0, 0.5, true, true});
  c.friction = opts.real("dem_friction", 0.5, "",
                         "Coulomb friction coefficient during relaxation (and loose growth)",
                         Range::closed(0.0, 10.0));
  c.restitution =
      opts.real("dem_restitution", 0.5, "", "normal restitution coefficient (viscous damping)",
                Range{0.0, 1.0, true, false});
  c.damping = dem::damping_model_from_name(
      opts.choice("dem_damping", "viscous", {"none", "viscous", "linear"},
                  "normal contact damping: viscous (Tsuji, set by -dem_restitution), linear (a "
                  "dashpot -c v_n on every touching pair and every bridge pulling at a gap, as "
                  "in the authors' code; c = -dem_damping_coefficient) or none"));
  c.damping_coefficient =
      opts.real("dem_damping_coefficient", 0.1, "force time/length",
                "c of -dem_damping linear (the authors' code: 0.1)", Range::closed(0.0, 1e6));
  if (c.damping != dem::DampingModel::linear && opts.was_set("dem_damping_coefficient"))
    throw InputError("option -dem_damping_coefficient has no effect without -dem_damping linear");
  if (c.damping != dem::DampingModel::viscous && opts.was_set("dem_restitution"))
    throw InputError("option -dem_restitution has no effect without -dem_damping viscous");
  c.rolling = dem::rolling_model_from_name(
      opts.choice("dem_rolling", "none", {"none", "spring", "capdem"},
                  "rolling resistance sub-model: none, spring (elastic-plastic rolling "
                  "spring, torque -k_r theta limited to mu_r R* F_n), or capdem (the authors' "
                  "code: k_r = (4/3) k_n a^2, limit c_r mu a_c F_n); during relaxation, and "
                  "during growth with -packing_protocol loose"));
  c.rolling_friction = opts.real("dem_rolling_friction", 0.1, "",
                                 "rolling resistance coefficient mu_r (-dem_rolling spring): "
                                 "rolling torque limit mu_r R* F_n",
                                 Range::closed(0.0, 10.0));
  c.kr_over_kt = opts.real("dem_rolling_stiffness", 1.0, "",
                           "rolling stiffness k_r / (k_t R*^2) (-dem_rolling spring)",
                           Range{0.0, 100.0, true, false});
  c.twisting = dem::twisting_model_from_name(
      opts.choice("dem_twisting", "none", {"none", "marshall", "capdem"},
                  "twisting resistance sub-model: none, marshall (twisting spring k_t a^2/2 "
                  "with limit 2/3 mu a F_n on the Hertz contact radius a), or capdem (the "
                  "authors' code: (4/3) k_n a^2, limit c_r a_c F_n); active like -dem_rolling"));
  c.roll_constant = opts.real("dem_roll_constant", 1.0, "",
                              "c_r of the capdem rolling and twisting limits (the authors' "
                              "ROLL_CONSTANT, 1)",
                              Range::closed(0.0, 100.0));
  for (const char* name : {"dem_rolling_friction", "dem_rolling_stiffness"})
    if (c.rolling != dem::RollingModel::spring && opts.was_set(name))
      throw InputError(std::string("option -") + name +
                       " has no effect without -dem_rolling spring");
  if (c.rolling != dem::RollingModel::capdem && c.twisting != dem::TwistingModel::capdem &&
      opts.was_set("dem_roll_constant"))
    throw InputError(
        "option -dem_roll_constant has no effect without -dem_rolling or -dem_twisting capdem");
  o.dem.dt_safety =
      opts.real("dem_dt_safety", 0.2, "", "DEM step as a fraction of the Rayleigh time",
                Range{0.0, 1.0, true, false});
  o.dem.skin = opts.real("dem_skin", 0.1, "length", "Verlet skin", Range::positive());
  o.dem.global_damping =
      opts.real("dem_global_damping", 0.1, "",
                "Cundall global damping during packing and of -mech_mode dynamic",
                Range{0.0, 1.0, false, true});
  o.dem.velocity_decay =
      opts.real("dem_velocity_decay", 0.0, "1/time",
                "the authors' global damping: every DEM step multiplies each velocity and spin by "
                "(1 - this dt) (the authors' code: 1; 0: off)",
                Range::closed(0.0, 1e6));
  o.compaction.target_porosity = o.packing.porosity;
  o.compaction.friction = c.friction;
  o.compaction.protocol = dem::packing_protocol_from_name(
      opts.choice("packing_protocol", "dense", {"dense", "loose"},
                  "packing protocol: dense (frictionless growth to -packing_porosity) or loose "
                  "(growth with friction and rolling resistance until jammed; -packing_porosity "
                  "is then the lowest porosity allowed)"));
  o.compaction.growth_rate = opts.real("dem_growth_rate", 2e-3, "1/time",
                                       "radius growth rate of the compaction", Range::positive());
  o.compaction.ke_threshold =
      opts.real("dem_ke_threshold", 1e-9, "energy",
                "kinetic energy per grain that ends the relaxation", Range::positive());
  o.compaction.max_steps =
      opts.integer("dem_max_steps", 0,
                   "DEM step budget of the packing (0: 400000 (N/2500)^(1/3), at least 400000)",
                   IntRange{0, 1000000000000});
  o.compaction.stall_steps = opts.integer(
      "dem_stall_steps", 0,
      "relaxation steps before an unsettled packing is quenched (all velocities set to 0; "
      "0: 50000 (N/2500)^(1/3), at least 50000)",
      IntRange{0, 1000000000000});
}

/// The -packing_tile* options.
void read_tiling_options(OptionReader& opts, SampleOptions& o) {
  opts.section("Tiling");
  const auto tiles = opts.reals(
      "packing_tile", {1.0, 1.0, 1.0}, "",
      "copies nx,ny,nz of the periodic packing (generated, cached or imported) along x,y,z",
      Range::closed(1.0, 1000.0));
  if (tiles.size() != 3 ||
      std::any_of(tiles.begin(), tiles.end(), [](double t) { return t != std::floor(t); }))
    throw InputError("option -packing_tile needs three whole numbers nx,ny,nz (each 1 to 1000)");
  o.tiles = {static_cast<int>(tiles[0]), static_cast<int>(tiles[1]), static_cast<int>(tiles[2])};
  o.tile_relax_scale =
      opts.real("packing_tile_relax", 0.0, "",
                "break the tile periodicity: shrink the tiled grains to this radius scale, shake, "
                "regrow and relax as the packing protocol does (0: exact copies; else 0.5 to 0.99)",
                Range::closed(0.0, 0.99));
  if (o.tile_relax_scale != 0.0 && o.tile_relax_scale < 0.5)
    throw InputError(
        "option -packing_tile_relax must be 0 (no relaxation) or between 0.5 and 0.99");
  o.tile_speed = opts.real(
      "packing_tile_speed", 0.1, "length/time",
      "speed of the random velocities given to the shrunk tiled grains (-packing_tile_relax)",
      Range{0.0, 10.0, true, false});
}

/// The -tess_* options, the packing cache, export, formats and overlap tolerance.
void read_tessellation_options(OptionReader& opts, SampleOptions& o) {
  opts.section("Tessellation");
  o.tess_halo =
      opts.real("tess_halo", 2.0, "diameters",
                "first ghost halo of the tessellation, in largest diameters (grows when the "
                "exactness check asks for more)",
                Range::closed(1.0, 100.0));
  const auto grid = opts.reals(
      "decomp_grid", {0.0, 0.0, 0.0}, "",
      "ranks px,py,pz of the domain decomposition along x,y,z (0,0,0: the grid of least ghost "
      "volume whose subdomains are wider than the halo)",
      Range::closed(0.0, 1.0e6));
  if (grid.size() != 3 ||
      std::any_of(grid.begin(), grid.end(), [](double t) { return t != std::floor(t); }) ||
      ((grid[0] == 0.0 || grid[1] == 0.0 || grid[2] == 0.0) &&
       !(grid[0] == 0.0 && grid[1] == 0.0 && grid[2] == 0.0)))
    throw InputError("option -decomp_grid needs three whole numbers px,py,pz, each at least 1 "
                     "(or 0,0,0 for an automatic grid)");
  o.grid.n = {static_cast<int>(grid[0]), static_cast<int>(grid[1]), static_cast<int>(grid[2])};
  o.cache = opts.flag("packing_cache", true, "reuse a packing made before with the same options");
  o.cache_dir = opts.text("packing_cache_dir", "out/packings", "directory of the packing cache");
  o.export_csv = opts.text("packing_export", "",
                           "write the packing to this file (CSV, LAMMPS dump or x y z r)");
  o.formats = geometry::read_packing_format_options(opts, o.packing.import_file);
  o.overlap_tolerance =
      opts.real("packing_overlap_tol", geometry::kDefaultOverlapTolerance, "",
                "largest overlap of two imported grains, as a fraction of the smaller radius "
                "(above 1 a grain could hold another's centre; duplicates are always refused)",
                Range::closed(0.0, 1.0));
}

/// What must be refused before any work: the export path, the memory, value checks, and an
/// imported packing read and checked now (a bad file is refused before any output).
void check_sample_options(const OptionReader& opts, SampleOptions& o) {
  const auto& c = o.dem.contact;
  // Checked now, before any work: the packing and its export come much later. The options are
  // read on every rank of PETSC_COMM_WORLD (the application's communicator).
  const std::string export_problem = opts.help_requested() ? "" : export_path_problem(o.export_csv);
  require_collective(PETSC_COMM_WORLD, export_problem.empty(), export_problem);
  if (o.packing.import_file.empty() && !opts.help_requested())
    check_memory(PETSC_COMM_WORLD, o.packing.n_grains * o.tiles.count());
  if (!(c.grain_modulus > 0))
    throw InputError("option -dem_modulus must be positive");
  if (!(c.friction >= 0))
    throw InputError("option -dem_friction must be non-negative");
  if (!(c.restitution > 0 && c.restitution <= 1))
    throw InputError("option -dem_restitution must lie in (0, 1]");
  if (!(o.dem.dt_safety > 0 && o.dem.dt_safety <= 1))
    throw InputError("option -dem_dt_safety must lie in (0, 1]");
  if (!(o.tess_halo >= 1.5))
    throw InputError("option -tess_halo must be at least 1.5 diameters");
  if (int size = 1; !o.grid.automatic() && (MPI_Comm_size(PETSC_COMM_WORLD, &size), true) &&
                    o.grid.count() != size)
    throw InputError("option -decomp_grid: " + o.grid.str() + " is " +
                     std::to_string(o.grid.count()) + " ranks, but the run has " +
                     std::to_string(size));
  if (!(o.compaction.growth_rate > 0))
    throw InputError("option -dem_growth_rate must be positive");
  // An imported packing is read and checked now, so a bad file is refused before any output.
  if (!o.packing.import_file.empty() && !opts.help_requested())
    o.imported = std::make_shared<const ImportedPacking>(
        read_imported_packing(PETSC_COMM_WORLD, o.packing.import_file, o.formats,
                              o.overlap_tolerance, o.tess_halo, o.grid));
}

/// The packing's identity: the cache key (untiled) and the options key (with the tiling).
void set_packing_keys(SampleOptions& o) {
  const auto& c = o.dem.contact;
  std::ostringstream key;
  const auto& p = o.packing;
  key << "v2 n=" << p.n_grains << " dist=" << p.distribution << " r=" << p.radius_min << ","
      << p.radius_max << " ln=" << p.lognormal_median << "," << p.lognormal_sigma
      << " sieve=" << p.sieve_file << " phi=" << p.porosity << " aspect=" << p.aspect.x << ","
      << p.aspect.y << "," << p.aspect.z << " seed=" << p.seed
      << " ins=" << p.insertion_solid_fraction << " E=" << c.grain_modulus << " nu=" << c.poisson
      << " mu=" << c.friction << " e=" << c.restitution << " dts=" << o.dem.dt_safety
      << " gd=" << o.dem.global_damping << " gr=" << o.compaction.growth_rate
      << " ke=" << o.compaction.ke_threshold;
  // Named only when set, so that the keys (and cached packings) of earlier runs stay valid.
  if (o.compaction.stall_steps > 0)
    key << " stall=" << o.compaction.stall_steps;
  if (c.rolling != dem::RollingModel::none)
    key << " roll=" << dem::to_string(c.rolling) << "," << c.rolling_friction << ","
        << c.kr_over_kt;
  if (c.twisting != dem::TwistingModel::none)
    key << " twist=" << dem::to_string(c.twisting);
  if (c.rolling == dem::RollingModel::capdem || c.twisting == dem::TwistingModel::capdem)
    key << " cr=" << c.roll_constant;
  if (c.damping != dem::DampingModel::viscous)
    key << " damping=" << dem::to_string(c.damping) << "," << c.damping_coefficient;
  if (o.dem.velocity_decay > 0.0)
    key << " decay=" << o.dem.velocity_decay;
  if (o.compaction.protocol != dem::PackingProtocol::dense)
    key << " protocol=" << dem::to_string(o.compaction.protocol)
        << " jam=" << o.compaction.jam_checks << "," << o.compaction.jam_relax;
  o.cache_key = key.str();
  // The untiled packing is cached; the tiling is part of the packing's identity (snapshots).
  if (!o.tiles.identity()) {
    key << " tile=" << o.tiles.nx << "," << o.tiles.ny << "," << o.tiles.nz;
    if (o.tile_relax_scale > 0.0)
      key << " relax=" << o.tile_relax_scale << " speed=" << o.tile_speed;
  }
  o.options_key = key.str();
}

} // namespace

SampleOptions read_sample_options(OptionReader& opts) {
  SampleOptions o;
  o.packing = geometry::read_packing_params(opts);
  read_dem_options(opts, o);
  read_tiling_options(opts, o);
  read_tessellation_options(opts, o);
  check_sample_options(opts, o);
  set_packing_keys(o);
  return o;
}

Sample::Sample(MPI_Comm comm, const SampleOptions& options) : comm_(comm), options_(options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string cache_path =
      options.cache_dir + "/packing-" + hex16(hash_string(options.cache_key)) + ".h5";
  if (!options.packing.import_file.empty()) {
    import_csv(options.packing.import_file);
    summary_.origin = "imported";
  } else if (options.cache && load_cache_or_warn(cache_path)) {
    summary_.origin = "cache";
  } else {
    {
      StageGuard stage(log_stage("DEM"));
      generate(options);
    }
    summary_.origin = "generated";
    adopt_as_cached();
    if (options.cache)
      save_cache(cache_path);
  }
  if (!options.tiles.identity()) {
    WP_PETSC(PetscLogStagePush(log_stage("DEM")));
    tile(options);
    WP_PETSC(PetscLogStagePop());
  }
  summary_.seconds_packing = seconds_since(t0);
  tessellate();
  if (!options.export_csv.empty())
    export_csv(options.export_csv, false);
}

void Sample::generate(const SampleOptions& o) {
  const auto& p = o.packing;
  dem::InsertionParams ins;
  ins.n_grains = p.n_grains;
  ins.radius_min = p.radius_min;
  ins.radius_max = p.radius_max;
  ins.solid_fraction = p.insertion_solid_fraction;
  ins.seed = p.seed;
  if (p.distribution != "uniform") {
    // Lognormal or sieve: radii from the counter-based draw of geometry::radius_from_hash,
    // a pure function of the insertion's per-candidate hash (rank-independent).
    std::vector<std::pair<double, double>> sieve;
    if (p.distribution == "sieve")
      sieve = geometry::read_sieve_curve(p.sieve_file);
    ins.radius_sampler = [p, sieve = std::move(sieve)](std::uint64_t h) {
      return geometry::radius_from_hash(p, h, sieve);
    };
  }
  // Insertion box from the expected solid volume (E[R³] of the distribution, estimated by
  // averaging the sampler over fixed hashes when it is not uniform).
  ins.mean_radius_cubed = dem::mean_radius_power(ins, 3);
  const double mean_d = 2.0 * dem::mean_radius_power(ins, 1);
  const double four_thirds_pi = 4.0 / 3.0 * std::numbers::pi;
  const geometry::Box box0 = geometry::box_for_porosity(static_cast<double>(p.n_grains) *
                                                            four_thirds_pi * ins.mean_radius_cubed,
                                                        p.porosity, p.aspect);
  geometry::check_box_size(box0, mean_d, "options -packing_n/-packing_aspect");
  const double halo = o.tess_halo * 2.0 * p.radius_max;
  dem::InsertionResult inserted;
  {
    parallel::Decomposition decomp0(comm_, box0, halo, o.grid);
    inserted = dem::random_insertion(ins, decomp0, grains_);
  }
  // Box from the solid volume actually drawn, so the compaction keeps the drawn radii (final
  // scale 1 up to rounding) and they span exactly [radius_min, radius_max]; the inserted
  // positions are scaled with the box (non-overlap kept at s0 · min(1, λ)).
  std::vector<double> volume(grains_.n_owned);
  for (std::size_t i = 0; i < grains_.n_owned; ++i)
    volume[i] = four_thirds_pi * std::pow(grains_.radius[i], 3);
  box_ =
      geometry::box_for_porosity(parallel::reproducible_sum(comm_, volume), p.porosity, p.aspect);
  geometry::check_box_size(box_, mean_d, "options -packing_n/-packing_aspect");
  const double lambda = box_.length.x / box0.length.x;
  for (std::size_t i = 0; i < grains_.n_owned; ++i)
    grains_.x[i] = box_.wrap(lambda * grains_.x[i]);
  decomp_ = std::make_unique<parallel::Decomposition>(comm_, box_, halo, options_.grid);
  decomp_->migrate(grains_);
  dem::CompactionParams compaction = o.compaction;
  compaction.initial_radius_scale = inserted.radius_scale * std::min(1.0, lambda);
  const dem::CompactionReport rep = dem::compact(grains_, *decomp_, o.dem, compaction);
  keep_drawn_radii(rep);
  summary_.dem_steps = rep.steps_growth + rep.steps_relax;
  summary_.quenches = rep.quenches;
  for (auto& v : grains_.v)
    v = {};
  for (auto& w : grains_.omega)
    w = {};
}

void Sample::keep_drawn_radii(const dem::CompactionReport& rep) {
  if (!rep.jammed)
    return;
  // A loose packing jammed at s_jam < s_f: scale positions, radii and box by s_f / s_jam, so
  // the radii are those drawn (as after a dense packing) and the porosity the one reached.
  const double g = rep.target_radius_scale / rep.radius_scale;
  grains_.clear_ghosts();
  for (std::size_t i = 0; i < grains_.n_owned; ++i) {
    grains_.x[i] = g * grains_.x[i];
    grains_.radius[i] *= g;
  }
  box_.length = g * box_.length;
  for (std::size_t i = 0; i < grains_.n_owned; ++i)
    grains_.x[i] = box_.wrap(grains_.x[i]);
  decomp_ = std::make_unique<parallel::Decomposition>(comm_, box_, decomp_->halo(), options_.grid);
  decomp_->migrate(grains_);
}

void Sample::tile(const SampleOptions& o) {
  const double halo = decomp_->halo();
  const geometry::Box tile_box = box_;
  dem::tile_packing(grains_, tile_box, o.tiles, comm_);
  box_ = dem::tiled_box(tile_box, o.tiles);
  decomp_ = std::make_unique<parallel::Decomposition>(comm_, box_, halo, options_.grid);
  decomp_->redistribute(grains_);
  summary_.tiles = o.tiles.count();
  if (o.tile_relax_scale > 0.0) {
    // The packing protocol from radius scale s0 back to the packing's own nominal porosity.
    std::vector<double> volume(grains_.n_owned);
    for (std::size_t i = 0; i < grains_.n_owned; ++i)
      volume[i] = sphere_volume(grains_.radius[i]);
    dem::CompactionParams c = o.compaction;
    c.target_porosity = 1.0 - parallel::reproducible_sum(comm_, volume) / box_.volume();
    c.initial_radius_scale = o.tile_relax_scale;
    dem::random_velocities(grains_, o.tile_speed, o.packing.seed ^ 0x74696c6552656c78ULL);
    const dem::CompactionReport rep = dem::compact(grains_, *decomp_, o.dem, c);
    keep_drawn_radii(rep);
    summary_.dem_steps += rep.steps_growth + rep.steps_relax;
    summary_.quenches += rep.quenches;
  }
  for (auto& v : grains_.v)
    v = {};
  for (auto& w : grains_.omega)
    w = {};
}

ImportedPacking read_imported_packing(MPI_Comm comm, const std::string& path,
                                      const geometry::PackingFormatOptions& formats,
                                      double overlap_tolerance, double tess_halo,
                                      const parallel::RankGrid& grid) {
  ImportedPacking in;
  // Each rank keeps the grains of its z slab (equal z layers, redistributed to the rank grid
  // later); the largest radius then sets the halo. Every format is read in parallel (each rank
  // its share of the lines). The format is given or detected: geometry/packing_import.hpp.
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  auto in_slab = [size](double z, const geometry::Box& box, int r) {
    return z >= box.length.z * r / size && z < box.length.z * (r + 1) / size;
  };
  geometry::ParsedPacking parsed =
      geometry::read_packing_file(comm, path, formats, [&](double z, const geometry::Box& box) {
        int r = std::clamp(static_cast<int>(z / box.length.z * size), 0, size - 1);
        while (r > 0 && !(z >= box.length.z * r / size))
          --r;
        while (r < size - 1 && !(z < box.length.z * (r + 1) / size))
          ++r;
        return in_slab(z, box, r) ? r : -1;
      });
  in.box = parsed.box;
  in.n_total = parsed.n_total;
  in.mine = std::move(parsed.grains);
  geometry::validate_imported_packing(comm, in.box, in.mine, path, overlap_tolerance);
  for (const auto& g : in.mine) {
    in.radius_max = std::max(in.radius_max, g.radius);
    in.mean_diameter += 2.0 * g.radius;
  }
  MPI_Allreduce(MPI_IN_PLACE, &in.radius_max, 1, MPI_DOUBLE, MPI_MAX, comm);
  MPI_Allreduce(MPI_IN_PLACE, &in.mean_diameter, 1, MPI_DOUBLE, MPI_SUM, comm);
  in.mean_diameter /= static_cast<double>(in.n_total);
  geometry::check_box_size(in.box, in.mean_diameter, path);
  // The decomposition's own check (box or slab thinner than the ghost halo), now.
  parallel::Decomposition probe(comm, in.box, tess_halo * 2.0 * in.radius_max, grid);
  return in;
}

void Sample::import_csv(const std::string& path) {
  const auto in = options_.imported ? options_.imported
                                    : std::make_shared<const ImportedPacking>(read_imported_packing(
                                          comm_, path, options_.formats, options_.overlap_tolerance,
                                          options_.tess_halo, options_.grid));
  box_ = in->box;
  decomp_ = std::make_unique<parallel::Decomposition>(
      comm_, box_, options_.tess_halo * 2.0 * in->radius_max, options_.grid);
  grains_ = dem::Particles{};
  for (const auto& g : in->mine)
    grains_.push_back(g.id, g.x, {}, {}, g.radius, sphere_volume(g.radius));
  grains_.n_owned = grains_.size();
  decomp_->redistribute(grains_); // from the reader's z slabs to the rank grid
}

namespace {
/// The rank grid refused the cached packing's box: the user's options, not a damaged cache.
struct GridRefused : InputError {
  using InputError::InputError;
};
} // namespace

bool Sample::load_cache_or_warn(const std::string& path) {
  try {
    return load_cache(path);
  } catch (const GridRefused&) {
    throw;
  } catch (const InputError& e) {
    // A damaged cache file is only a cache: say so and make the packing again (the new one
    // replaces it). Reads of the file fail alike on every rank, so all ranks get here.
    PetscPrintf(comm_, "wetpack: warning: packing cache unusable, making the packing again: %s\n",
                e.what());
    return false;
  }
}

void Sample::adopt_as_cached() {
  // What load_cache makes of this packing's file: ids, positions and radii alone (no contact
  // springs, rolls or forces of the protocol), the owned grains sorted by id, the halo from
  // the largest radius. A run on a packing just made then equals, bit for bit, a run on its
  // cached copy (before, the springs entered the frozen packing's contact stress: q_eff of the
  // default scene 1.5 % apart, and the grains' order the sums' last bits).
  dem::Particles p;
  double r_max = 0.0;
  for (std::size_t i = 0; i < grains_.n_owned; ++i) {
    p.push_back(grains_.id[i], grains_.x[i], {}, {}, grains_.radius[i],
                sphere_volume(grains_.radius[i]));
    r_max = std::max(r_max, grains_.radius[i]);
  }
  p.n_owned = p.size();
  MPI_Allreduce(MPI_IN_PLACE, &r_max, 1, MPI_DOUBLE, MPI_MAX, comm_);
  decomp_ = std::make_unique<parallel::Decomposition>(comm_, box_, options_.tess_halo * 2.0 * r_max,
                                                      options_.grid);
  grains_ = std::move(p);
  decomp_->redistribute(grains_);
}

bool Sample::load_cache(const std::string& path) {
  const bool exists = std::filesystem::exists(path);
  if (!all_ok(comm_, exists))
    return false;
  io::H5File f = io::H5File::open_read(comm_, path);
  if (f.read_string_attribute("/", "packing_key") != options_.cache_key)
    return false;
  box_.length = {f.read_double_attribute("/", "box_x"), f.read_double_attribute("/", "box_y"),
                 f.read_double_attribute("/", "box_z")};
  const std::int64_t n = f.row_count("/grains/id");
  double r_max = f.read_double_attribute("/", "radius_max");
  try {
    decomp_ = std::make_unique<parallel::Decomposition>(
        comm_, box_, options_.tess_halo * 2.0 * r_max, options_.grid);
  } catch (const InputError& e) {
    throw GridRefused(e.what());
  }
  grains_ = dem::Particles{};
  // Each rank reads its own contiguous block of rows (N/P, in chunks), then the grains go to
  // the owners of their slabs in one all-to-all: no rank reads or holds all N rows. The owned
  // set and its order (by id) are those of reading every row and keeping one's own.
  const int rank = decomp_->rank(), size = decomp_->size();
  const std::int64_t lo = n * rank / size, hi = n * (rank + 1) / size;
  const std::int64_t block = 1 << 16;
  const std::int64_t longest =
      (n + size - 1) / size; // the same on every rank: same number of reads
  for (std::int64_t b = 0; b * block < longest || b == 0; ++b) {
    const std::int64_t first = std::min(hi, lo + b * block),
                       last = std::min(hi, lo + (b + 1) * block);
    auto id = f.read_rows<std::int64_t>("/grains/id", first, last);
    auto x = f.read_vec3_rows("/grains/position", first, last);
    auto r = f.read_rows<double>("/grains/radius", first, last);
    for (std::size_t k = 0; k < id.size(); ++k)
      grains_.push_back(id[k], x[k], {}, {}, r[k], sphere_volume(r[k]));
  }
  grains_.n_owned = grains_.size();
  decomp_->redistribute(grains_);
  return true;
}

void Sample::save_cache(const std::string& path) const {
  std::error_code ec;
  std::filesystem::create_directories(options_.cache_dir, ec);
  io::H5File f = io::H5File::create_atomic(comm_, path, true);
  const std::size_t n = grains_.n_owned;
  f.write_1d("/grains/id", std::span<const std::int64_t>(grains_.id.data(), n));
  f.write_vec3("/grains/position", std::span<const Vec3>(grains_.x.data(), n));
  f.write_1d("/grains/radius", std::span<const double>(grains_.radius.data(), n));
  double r_max = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    r_max = std::max(r_max, grains_.radius[k]);
  MPI_Allreduce(MPI_IN_PLACE, &r_max, 1, MPI_DOUBLE, MPI_MAX, comm_);
  f.write_attribute("/", "packing_key", options_.cache_key);
  f.write_attribute("/", "box_x", box_.length.x);
  f.write_attribute("/", "box_y", box_.length.y);
  f.write_attribute("/", "box_z", box_.length.z);
  f.write_attribute("/", "radius_max", r_max);
  io::write_provenance(f, io::make_provenance(comm_, {"wetpack-packing", 1}, options_.cache_key));
  f.commit();
}

void Sample::tessellate() {
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<geometry::CellGraph> graph;
  {
    StageGuard stage(log_stage("Tessellate"));
    // The halo starts at -tess_halo (or the one a tessellation before needed) and grows to what
    // the exactness check asks for, within what the rank grid allows.
    double halo = std::max(decomp_->halo(), summary_.tess_halo);
    for (;;) {
      decomp_->migrate(grains_);
      decomp_->build_ghosts(grains_, halo);
      try {
        graph = std::make_shared<geometry::CellGraph>(
            geometry::tessellate(comm_, grains_.view(), box_, decomp_->subdomain(halo)));
        break;
      } catch (const geometry::HaloTooThin& e) {
        const double wider = std::max(1.05 * e.needed, 1.25 * halo);
        if (wider > decomp_->max_halo()) {
          std::ostringstream msg;
          msg << e.what() << "; the rank grid " << decomp_->grid().str()
              << " allows a halo of at most " << decomp_->max_halo()
              << ": use fewer ranks or another -decomp_grid";
          throw RunError(msg.str());
        }
        halo = std::min(wider, decomp_->max_halo());
      }
    }
    summary_.tess_halo = halo;
    summary_.rank_grid = decomp_->grid().str();
    grains_.clear_ghosts();
    grains_.shrink_to_fit(); // the ghosts' room is not needed until the next tessellation
  }
  summary_.seconds_tessellation = seconds_since(t0);
  graph_ = std::move(graph);
  const geometry::CellGraph& g = *graph_;

  // V_cell, V_void, 4/3πR³, contacts, diameters per cell; reproducible sums (the mean diameter
  // scales ψ̄ and the retessellation threshold: the same bits on every rank count).
  std::vector<double> terms(5 * g.n_owned, 0.0);
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    double* t = terms.data() + 5 * i;
    t[0] = g.volume[i];
    t[1] = g.void_volume[i];
    t[2] = sphere_volume(g.radius[i]);
    t[4] = 2.0 * g.radius[i];
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
      if (g.face_distance[f] < g.radius[i] + g.radius[g.face_cell[f]])
        t[3] += 1;
  }
  long long faces = static_cast<long long>(g.n_faces());
  const std::vector<double> sums = parallel::reproducible_sums(comm_, terms, 5);
  MPI_Allreduce(MPI_IN_PLACE, &faces, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  summary_.n_grains = g.n_global;
  summary_.n_faces = faces / 2;
  summary_.box_volume = box_.volume();
  summary_.cell_volume_sum = sums[0];
  summary_.porosity_cells = sums[1] / sums[0];
  summary_.porosity_nominal = 1.0 - sums[2] / box_.volume();
  summary_.coordination = sums[3] / static_cast<double>(g.n_global);
  summary_.mean_diameter = sums[4] / static_cast<double>(g.n_global);
}

void Sample::write(io::H5File& f) const {
  const geometry::CellGraph& g = *graph_;
  const std::size_t n = g.n_owned;
  f.write_1d("/grains/id", std::span<const std::int64_t>(g.gid.data(), n));
  // One Polyvertex cell per grain in the XDMF companions (ParaView's readers need it).
  f.write_2d("/grains/vertex", io::vertex_connectivity_rows(comm_, static_cast<std::int64_t>(n)),
             1);
  f.write_vec3("/grains/position", std::span<const Vec3>(g.centre.data(), n), "length");
  f.write_1d("/grains/radius", std::span<const double>(g.radius.data(), n), "length");
  std::vector<Vec3> vel(n);
  for (std::size_t k = 0; k < n && k < grains_.n_owned; ++k)
    vel[k] = grains_.v[k];
  f.write_vec3("/grains/velocity", vel, "length/time");
  f.write_1d("/cells/volume", std::span<const double>(g.volume.data(), n), "length^3");
  f.write_1d("/cells/void_volume", std::span<const double>(g.void_volume.data(), n), "length^3");
  f.write_1d("/cells/grain_volume", std::span<const double>(g.grain_volume.data(), n), "length^3");
  std::vector<std::int64_t> fi, fj;
  std::vector<std::int32_t> cut;
  fi.reserve(g.n_faces());
  for (std::size_t i = 0; i < n; ++i)
    for (int k = g.face_begin[i]; k < g.face_begin[i + 1]; ++k) {
      fi.push_back(g.gid[i]);
      fj.push_back(g.gid[g.face_cell[k]]);
      cut.push_back(g.face_cut[k]);
    }
  f.write_1d("/faces/i", fi);
  f.write_1d("/faces/j", fj);
  f.write_1d("/faces/area", g.face_area, "length^2");
  f.write_1d("/faces/distance", g.face_distance, "length");
  f.write_1d("/faces/cut", cut);
}

void Sample::export_csv(const std::string& path, bool overwrite) const {
  const geometry::CellGraph& g = *graph_;
  std::vector<geometry::ImportedGrain> owned;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    owned.push_back({g.gid[i], g.centre[i], g.radius[i]});
  geometry::write_packing_file(comm_, path,
                               geometry::export_format_for(path, options_.formats.export_format),
                               box_, owned, overwrite);
}

} // namespace wetpack::scene
