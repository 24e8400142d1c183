// Per-material SI tables of a dimensionless run and the comparison with measured data.
#include "wetpack/scene/material_output.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/io/output_manifest.hpp"

namespace wetpack::scene {

MaterialOptions read_material_options(OptionReader& opts) {
  MaterialOptions m;
  const std::string list = opts.text("scene_materials", "",
                                     "Table 2 materials to convert the run to SI (comma-separated)");
  m.measured = opts.text("scene_measured", "", "measured retention data CSV to compare with (see README)");
  const auto range = opts.reals("scene_theta_range", {0.32, 0.75}, "",
                                "Theta_min,Theta_max converting a measured water content to S_eff", Range::closed(0.0, 1.0));
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ','))
    if (!name.empty()) {
      find_material(name);  // InputError listing the valid names
      m.names.push_back(name);
    }
  if (range.size() != 2 || !(range[1] > range[0]))
    throw InputError("option -scene_theta_range needs Theta_min,Theta_max with Theta_max > Theta_min");
  m.Theta_min = range[0];
  m.Theta_max = range[1];
  if (!m.measured.empty() && m.names.empty())
    throw InputError("option -scene_measured needs -scene_materials (to normalise the data)");
  if (!m.measured.empty() && !std::filesystem::exists(m.measured))
    throw InputError(m.measured + ": cannot open measured data (option -scene_measured)");
  // Parsed now, so a malformed file is refused before the run, not after it.
  for (const auto& name : m.names)
    if (!m.measured.empty()) read_measurements(m.measured, find_material(name), m.Theta_min, m.Theta_max);
  return m;
}

std::vector<std::string> write_material_tables(MPI_Comm comm, const std::string& dir,
                                               const std::vector<StepRecord>& records,
                                               const MaterialOptions& options, double porosity) {
  std::vector<std::string> lines;
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (options.names.empty()) return lines;
  int last_cycle = 0;
  for (const auto& r : records) last_cycle = std::max(last_cycle, r.cycle);
  Loop loop = extract_loop(records, last_cycle);
  for (const auto& name : options.names) {
    const Material& m = find_material(name);
    std::FILE* f = nullptr;
    if (rank == 0) {
      io::manifest_add(dir, "materials/");
      io::manifest_add(dir, "materials/" + name + ".csv");
      std::filesystem::create_directories(dir + "/materials");
      f = std::fopen((dir + "/materials/" + name + ".csv").c_str(), "w");
    }
    if (!all_ok(comm, rank != 0 || f)) throw RunError(dir + "/materials/" + name + ".csv: cannot write");
    if (rank == 0) {
      std::fprintf(f, "# %s: rho %g kg/m3, gamma %g N/m, d_mean %g m\n", name.c_str(), m.rho, m.gamma, m.d_mean);
      std::fprintf(f, "time,phase,cycle,Sr,psi_bar,psi_Pa,head_m,Theta\n");
      for (const auto& r : records)
        std::fprintf(f, "%.17g,%s,%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", r.time,
                     r.direction > 0 ? "wetting" : "drainage", r.cycle, r.Sr, r.psi_bar,
                     psi_si(r.psi_bar, m), head_m(r.psi_bar, m), porosity * r.Sr);
      std::fclose(f);
    }
    if (!options.measured.empty()) {
      const auto points = read_measurements(options.measured, m, options.Theta_min, options.Theta_max);
      const double r_wet = branch_correlation({loop.S_wet, loop.psi_wet}, points, kWetting);
      const double r_drain = branch_correlation({loop.S_drain, loop.psi_drain}, points, kDrainage);
      char buf[256];
      std::snprintf(buf, sizeof buf, "# r_c %s (loop %d): wetting %.3f, drainage %.3f", name.c_str(),
                    last_cycle, r_wet, r_drain);
      lines.push_back(buf);
    }
  }
  if (rank == 0 && !lines.empty()) {
    std::ofstream log(dir + "/run.log", std::ios::app);
    for (const auto& l : lines) log << l << '\n';
  }
  return lines;
}

}  // namespace wetpack::scene
