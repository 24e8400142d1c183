// Validation of -initial_state files (see state_check.hpp): every value the restart reads is
// checked before any packing work; the packing hashes once the sample exists.
#include "wetpack/scene/state_check.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <petscsys.h>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/io/hdf5_file.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/scene/run_output.hpp"

namespace wetpack::scene {
namespace {

std::string format_17g(double v) { return format_g(v, 17); }


std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

/// Calls fn(begin, end) over this rank's share of `n` rows in chunks; every rank makes the
/// same number of calls (empty ranges at the end), as the collective reads need.
template <class Fn> void for_my_rows(MPI_Comm comm, std::int64_t n, Fn fn) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const auto [lo, hi] = io::block_rows(n, rank, size);
  const std::int64_t chunk = 1 << 16, longest = n / size + 1;
  for (std::int64_t c = 0; c * chunk < longest; ++c) {
    const std::int64_t b = std::min(hi, lo + c * chunk), e = std::min(hi, b + chunk);
    fn(b, e);
  }
}

/// The first differing "name=value" token of two packing keys, as "name: a (file) vs b".
std::string key_difference(const std::string& file_key, const std::string& run_key) {
  std::istringstream a(file_key), b(run_key);
  std::string ta, tb;
  while (true) {
    const bool ha = static_cast<bool>(a >> ta), hb = static_cast<bool>(b >> tb);
    if (!ha || !hb)
      return "'" + file_key + "'";
    if (ta != tb)
      return ta + " in the file, " + tb + " in this run";
  }
}

void check_identity(io::H5File& f, const std::string& path, const StateExpectation& e) {
  const std::int64_t n = f.read_int_attribute("/", "n_grains");
  if (n < 1 || n != f.row_count("/grains/id") || n != f.row_count("/water/V") ||
      n != f.row_count("/restart/last_change") || n != f.row_count("/cells/void_volume"))
    throw InputError(path + ": the grain count " + std::to_string(n) +
                     " does not match its datasets");
  if (e.n_grains >= 0 && n != e.n_grains)
    throw InputError(path + ": holds " + std::to_string(n) + " grains but this run's packing has " +
                     std::to_string(e.n_grains) + " (option -packing_n)");
  const std::string origin = f.read_string_attribute("/", "packing_origin");
  if (!e.packing_key.empty() && origin != "imported") {
    const std::string key = f.read_string_attribute("/", "packing_key");
    if (key != e.packing_key)
      throw InputError(path + ": was made on another packing (" +
                       key_difference(key, e.packing_key) +
                       "); restart with the packing options it was made with");
  }
}

void check_scalars(io::H5File& f, const std::string& path) {
  auto real = [&](const char* name, bool ok_if(double)) {
    const double v = f.read_double_attribute("/", name);
    if (!ok_if(v))
      throw InputError(path + ": attribute " + name + " = " + format_17g(v) + " is out of range");
    return v;
  };
  auto count = [&](const char* name) {
    const std::int64_t v = f.read_int_attribute("/", name);
    if (v < 0)
      throw InputError(path + ": attribute " + name + " = " + std::to_string(v) + " is negative");
    return v;
  };
  real("time", [](double v) { return std::isfinite(v) && v >= 0.0; });
  real("dt", [](double v) { return std::isfinite(v) && v > 0.0; });
  real("predictor_dt", [](double v) { return std::isfinite(v) && v >= 0.0; });
  real("water_initial", [](double v) { return std::isfinite(v) && v > 0.0; });
  real("inflow_cumulative", [](double v) { return std::isfinite(v); });
  real("recorder_path", [](double v) { return std::isfinite(v) && v >= 0.0; });
  for (const char* c :
       {"steps", "failures", "stalled_steps", "recorder_steps", "recorder_snapshots",
        "stat_bridge_steps", "stat_outside_calibration", "stat_area_fallbacks"})
    count(c);
  const std::int64_t direction = f.read_int_attribute("/", "direction");
  const std::int64_t cycle = count("cycle");
  if (direction != 1 && direction != -1)
    throw InputError(path + ": attribute direction = " + std::to_string(direction) +
                     " must be 1 (wetting) or -1 (drainage)");
  if (cycle == 0 && direction != 1)
    throw InputError(path + ": cycle 0 is the initial wetting, but direction is drainage");
}

/// Water, void volumes and predictor per grain; returns Σ V over all grains.
double check_grains(MPI_Comm comm, io::H5File& f, const std::string& path) {
  std::string problem;
  double sum = 0.0;
  for_my_rows(comm, f.row_count("/grains/id"), [&](std::int64_t b, std::int64_t e) {
    const auto id = f.read_rows<std::int64_t>("/grains/id", b, e);
    const auto V = f.read_rows<double>("/water/V", b, e);
    const auto Vv = f.read_rows<double>("/cells/void_volume", b, e);
    const auto dV = f.read_rows<double>("/restart/last_change", b, e);
    for (std::size_t k = 0; k < id.size() && problem.empty(); ++k) {
      const std::string grain = " of grain " + std::to_string(id[k]);
      if (!(std::isfinite(Vv[k]) && Vv[k] > 0.0))
        problem = path + ": /cells/void_volume" + grain + " = " + format_17g(Vv[k]) + " must be positive";
      else if (!(std::isfinite(V[k]) && V[k] > 0.0 && V[k] < Vv[k]))
        problem = path + ": /water/V" + grain + " = " + format_17g(V[k]) +
                  " must lie strictly between 0 and the cell's void volume " + format_17g(Vv[k]);
      else if (!(std::isfinite(dV[k]) && std::abs(dV[k]) < Vv[k]))
        problem = path + ": /restart/last_change" + grain + " = " + format_17g(dV[k]) + " is out of range";
      sum += V[k];
    }
  });
  require_collective(comm, problem.empty(), problem);
  MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_DOUBLE, MPI_SUM, comm);
  return sum;
}

void check_faces(MPI_Comm comm, io::H5File& f, const std::string& path, const StateExpectation& e) {
  std::string problem;
  const double tol = 1e-12;
  for_my_rows(comm, f.row_count("/restart/faces/i"), [&](std::int64_t b, std::int64_t end) {
    const auto i = f.read_rows<std::int64_t>("/restart/faces/i", b, end);
    const auto j = f.read_rows<std::int64_t>("/restart/faces/j", b, end);
    const auto th = f.read_rows<double>("/restart/faces/theta", b, end);
    const auto Vr = f.read_rows<double>("/restart/faces/V_ref", b, end);
    for (std::size_t k = 0; k < i.size() && problem.empty(); ++k) {
      const std::string bridge = " of bridge " + std::to_string(i[k]) + "-" + std::to_string(j[k]);
      if (i[k] == j[k])
        problem = path + ": /restart/faces" + bridge + " joins a grain to itself";
      else if (!(std::isfinite(th[k]) && th[k] >= e.theta_min - tol && th[k] <= e.theta_max + tol))
        problem = path + ": contact angle" + bridge + " = " + format_17g(th[k]) +
                  " rad lies outside this run's [" + format_17g(e.theta_min) + ", " + format_17g(e.theta_max) +
                  "] (options -water_theta_min/max)";
      else if (!(std::isfinite(Vr[k]) && Vr[k] >= 0.0))
        problem =
            path + ": /restart/faces/V_ref" + bridge + " = " + format_17g(Vr[k]) + " is out of range";
    }
  });
  require_collective(comm, problem.empty(), problem);
}

void check_history(io::H5File& f, const std::string& path) {
  for (double t : f.read_all<double>("/restart/turning_times"))
    if (!(std::isfinite(t) && t >= 0.0))
      throw InputError(path + ": /restart/turning_times holds " + format_17g(t));
  const auto rec = f.read_all<double>("/restart/records");
  if (rec.size() % kRecordColumns != 0)
    throw InputError(path + ": /restart/records has the wrong shape");
  for (std::size_t r = 0; r < rec.size(); r += kRecordColumns) {
    for (std::size_t c = 0; c < kRecordColumns; ++c)
      if (!std::isfinite(rec[r + c]))
        throw InputError(path + ": /restart/records row " + std::to_string(r / kRecordColumns) +
                         " holds " + format_17g(rec[r + c]));
    if (rec[r] < 0.0 || std::abs(rec[r + 1]) != 1.0 || rec[r + 2] < 0.0)
      throw InputError(path + ": /restart/records row " + std::to_string(r / kRecordColumns) +
                       " has a bad time, phase or cycle");
  }
  // The last record is the state itself (the restarted run's first row of retention.csv).
  const std::size_t n = rec.size();
  if (n == 0 || rec[n - kRecordColumns] != f.read_double_attribute("/", "time") ||
      rec[n - kRecordColumns + 1] != static_cast<double>(f.read_int_attribute("/", "direction")) ||
      rec[n - kRecordColumns + 2] != static_cast<double>(f.read_int_attribute("/", "cycle")))
    throw InputError(path + ": /restart/records does not end at the state's time, phase and cycle");
}

/// "-name value" lines as a map (values may contain spaces).
std::map<std::string, std::string> option_map(const std::string& text) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.size() > 1 && line[0] == '-') {
      const auto sp = line.find(' ');
      out[line.substr(1, sp == std::string::npos ? std::string::npos : sp - 1)] =
          sp == std::string::npos ? "" : line.substr(sp + 1);
    }
  return out;
}

bool changes_numbers(const std::string& name) {
  static const std::set<std::string> ignored = {"scene",
                                                "run",
                                                "initial_state",
                                                "overwrite",
                                                "quiet",
                                                "scene_run",
                                                "scan_cycles",
                                                "scan_max_time",
                                                "scan_loop_tol",
                                                "packing_cache",
                                                "packing_cache_dir",
                                                "packing_export",
                                                "scene_materials",
                                                "scene_measured",
                                                "scene_theta_range"};
  return name.rfind("output_", 0) != 0 && !ignored.count(name);
}

} // namespace

std::string differing_options(const std::string& file_options, const std::string& run_options) {
  const auto a = option_map(file_options), b = option_map(run_options);
  std::string out;
  int listed = 0;
  for (const auto& [name, value] : b) {
    const auto it = a.find(name);
    if (!changes_numbers(name) || (it != a.end() && it->second == value))
      continue;
    if (++listed > 4) {
      out.append("; ...");
      break;
    }
    if (!out.empty())
      out.append("; ");
    out.append("-").append(name).append(" ").append(it == a.end() ? "(unset)" : it->second);
    out.append(" there, ").append(value).append(" here");
  }
  return out;
}

void check_state_file(MPI_Comm comm, const std::string& path, const StateExpectation& e) {
  namespace fs = std::filesystem;
  if (!fs::exists(path))
    throw InputError(path + ": cannot open state file (option -initial_state)");
  std::error_code ec;
  const fs::path file = fs::weakly_canonical(path, ec);
  fs::path dir = fs::weakly_canonical(e.output_dir, ec).lexically_normal();
  if (dir.filename().empty())
    dir = dir.parent_path(); // "out/" names the directory "out"
  if (!e.output_dir.empty() &&
      std::mismatch(dir.begin(), dir.end(), file.begin(), file.end()).first == dir.end())
    throw InputError(path + ": lies inside the output directory " + e.output_dir +
                     " of this run; copy it elsewhere or choose another -output_dir");
  io::H5File f = io::H5File::open_read(comm, path);
  try {
    io::require_schema(f, "wetpack-state", kStateSchemaVersion, path);
  } catch (const InputError& err) {
    throw InputError(std::string(err.what()) +
                     " (a run restarts only from snapshots of this wetpack's schema)");
  }
  check_identity(f, path, e);
  check_scalars(f, path);
  const double water = check_grains(comm, f, path);
  check_faces(comm, f, path, e);
  check_history(f, path);
  const double w0 = f.read_double_attribute("/", "water_initial");
  const double inflow = f.read_double_attribute("/", "inflow_cumulative");
  if (!(std::abs(water - w0 - inflow) <= 1e-6 * w0))
    throw InputError(path + ": the water balance does not hold (water " + format_17g(water) +
                     ", initial " + format_17g(w0) + ", cumulative inflow " + format_17g(inflow) + ")");
  if (!e.options.empty()) {
    const std::string diff = differing_options(f.read_string_attribute("/", "options"), e.options);
    if (!diff.empty())
      PetscPrintf(comm,
                  "wetpack: warning: %s was made with other options (%s): the run goes on from it, "
                  "but not as the original run would have\n",
                  path.c_str(), diff.c_str());
  }
}

SampleHashes sample_hashes(MPI_Comm comm, const geometry::CellGraph& g) {
  std::uint64_t h[2] = {0, 0};
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    const std::uint64_t id = geometry::splitmix64(static_cast<std::uint64_t>(g.gid[i]));
    h[0] += geometry::splitmix64(id ^ bits(g.radius[i]));
    h[1] += geometry::splitmix64(geometry::splitmix64(geometry::splitmix64(id ^ bits(g.centre[i].x)) ^ bits(g.centre[i].y)) ^ bits(g.centre[i].z));
  }
  MPI_Allreduce(MPI_IN_PLACE, h, 2, MPI_UINT64_T, MPI_SUM, comm);
  return {h[0], h[1]};
}

void check_state_sample(MPI_Comm comm, const std::string& path, const geometry::CellGraph& g) {
  const SampleHashes mine = sample_hashes(comm, g);
  io::H5File f = io::H5File::open_read(comm, path);
  const auto grains = static_cast<std::uint64_t>(f.read_int_attribute("/", "hash_grains"));
  const auto positions = static_cast<std::uint64_t>(f.read_int_attribute("/", "hash_positions"));
  if (f.read_int_attribute("/", "n_grains") != g.n_global)
    throw InputError(path + ": holds " + std::to_string(f.read_int_attribute("/", "n_grains")) +
                     " grains but this run's packing has " + std::to_string(g.n_global));
  if (grains != mine.grains)
    throw InputError(path +
                     ": was made on another packing (grain ids and radii differ, same count " +
                     std::to_string(g.n_global) + ")");
  if (positions != mine.positions)
    throw InputError(path + ": was made on another packing (the initial grain positions differ)");
}

} // namespace wetpack::scene
