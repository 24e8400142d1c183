// Validation of -initial_state files (see state_check.hpp): the file's place, then every value
// the restart reads (io::validate_checkpoint) before any packing work; the packing hashes once
// the sample exists.
#include "wetpack/scene/state_check.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <petscsys.h>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/io/checkpoint.hpp"

namespace wetpack::scene {
namespace {

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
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
  io::validate_checkpoint(comm, f, path, {e.packing_key, e.n_grains, e.theta_min, e.theta_max});
  if (!e.options.empty() && e.formable_gap >= 0.0) {
    const auto file = option_map(f.read_string_attribute("/", "options"));
    const auto it = file.find("bridge_formation_gap");
    const double there =
        it == file.end() ? e.formable_gap : std::strtod(it->second.c_str(), nullptr);
    if (!(there <= e.formable_gap))
      throw InputError("option -transport_jacobian_pattern formable: " + path +
                       " was made with -bridge_formation_gap " + it->second + " (" +
                       format_g(e.formable_gap) +
                       " here), so its bridges may sit on faces this run cannot form one on; use "
                       "-transport_jacobian_pattern all");
  }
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
    h[1] += geometry::splitmix64(
        geometry::splitmix64(geometry::splitmix64(id ^ bits(g.centre[i].x)) ^ bits(g.centre[i].y)) ^
        bits(g.centre[i].z));
  }
  MPI_Allreduce(MPI_IN_PLACE, h, 2, MPI_UINT64_T, MPI_SUM, comm);
  return {h[0], h[1]};
}

void check_state_sample(MPI_Comm comm, const std::string& path, const geometry::CellGraph& g) {
  const SampleHashes mine = sample_hashes(comm, g);
  io::H5File f = io::H5File::open_read(comm, path);
  const io::CheckpointHeader h = io::read_checkpoint_header(f);
  const std::uint64_t grains = h.hash_grains, positions = h.hash_positions;
  if (h.n_grains != g.n_global)
    throw InputError(path + ": holds " + std::to_string(h.n_grains) +
                     " grains but this run's packing has " + std::to_string(g.n_global));
  if (grains != mine.grains)
    throw InputError(path +
                     ": was made on another packing (grain ids and radii differ, same count " +
                     std::to_string(g.n_global) + ")");
  if (positions != mine.positions)
    throw InputError(path + ": was made on another packing (the initial grain positions differ)");
}

} // namespace wetpack::scene
