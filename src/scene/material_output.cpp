// Per-material SI tables of a dimensionless run and the comparison with measured data.
#include "wetpack/scene/material_output.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/io/csv_writer.hpp"
#include "wetpack/io/output_manifest.hpp"

namespace wetpack::scene {

namespace {

/// The user's own material from -material_* (empty when -material_d_mean is not given).
std::optional<Material> own_material(OptionReader& opts) {
  const double d = opts.real("material_d_mean", 0.0, "m",
                             "mean grain diameter of your own material (defines it)",
                             Range{0.0, 1.0, false, true});
  const double gamma =
      opts.real("material_gamma", 0.073, "N/m", "surface tension of your own material's liquid",
                Range{0.0, 1.0, true, true});
  const double rho = opts.real("material_rho", 1000.0, "kg/m^3",
                               "liquid density of your own material", Range{0.0, 1e5, true, true});
  const std::string name =
      opts.text("material_name", "own", "name of your own material (materials/<name>.csv)");
  if (!opts.was_set("material_d_mean")) {
    for (const char* o : {"material_gamma", "material_rho", "material_name"})
      if (opts.was_set(o))
        throw InputError(std::string("option -") + o +
                         " needs -material_d_mean (your material's mean diameter, m)");
    return std::nullopt;
  }
  if (!(d > 0 && d < 1))
    throw InputError("option -material_d_mean must be a diameter in metres, in (0, 1)");
  if (!(gamma > 0 && gamma < 1))
    throw InputError("option -material_gamma must be a surface tension in N/m, in (0, 1)");
  if (!(rho > 0 && rho < 1e5))
    throw InputError("option -material_rho must be a density in kg/m^3, in (0, 1e5)");
  const bool word = !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-';
  });
  if (!word)
    throw InputError(
        "option -material_name: use letters, digits, '_' or '-' (it names materials/<name>.csv)");
  for (const auto& m : table2_materials())
    if (m.name == name)
      throw InputError("option -material_name " + name +
                       " is a Table 2 material; choose another name");
  // Contact angles are those of the run (-water_theta_min/max); they are not used here.
  return Material{name, rho, gamma, d, 0.0, 0.0};
}

} // namespace

MaterialOptions read_material_options(OptionReader& opts) {
  MaterialOptions m;
  const std::string list = opts.text(
      "scene_materials", "", "Table 2 materials to convert the run to SI (comma-separated)");
  const auto own = own_material(opts);
  m.measured =
      opts.text("scene_measured", "", "measured retention data CSV to compare with (see README)");
  const auto range = opts.reals("scene_theta_range", {0.32, 0.75}, "",
                                "Theta_min,Theta_max converting a measured water content to S_eff",
                                Range::closed(0.0, 1.0));
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ','))
    if (!name.empty())
      m.materials.push_back(find_material(name)); // InputError listing the valid names
  if (own)
    m.materials.push_back(*own);
  if (range.size() != 2 || !(range[1] > range[0]))
    throw InputError(
        "option -scene_theta_range needs Theta_min,Theta_max with Theta_max > Theta_min");
  m.Theta_min = range[0];
  m.Theta_max = range[1];
  if (!m.measured.empty() && m.materials.empty())
    throw InputError("option -scene_measured needs -scene_materials or -material_d_mean (to "
                     "normalise the data)");
  if (!m.measured.empty() && !std::filesystem::exists(m.measured))
    throw InputError(m.measured + ": cannot open measured data (option -scene_measured)");
  // Parsed now, so a malformed file is refused before the run, not after it.
  for (const auto& material : m.materials)
    if (!m.measured.empty())
      read_measurements(m.measured, material, m.Theta_min, m.Theta_max);
  return m;
}

std::vector<std::string> write_material_tables(MPI_Comm comm, const std::string& dir,
                                               const std::vector<StepRecord>& run_records,
                                               const std::vector<StepRecord>& curve,
                                               const MaterialOptions& options, double porosity) {
  std::vector<std::string> lines;
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (options.materials.empty())
    return lines;
  // The curve when it holds the whole run (not so after a restart: it starts there).
  const bool whole = !curve.empty() && !run_records.empty() &&
                     curve.front().time == run_records.front().time &&
                     curve.back().time == run_records.back().time;
  const std::vector<StepRecord>& records = whole ? curve : run_records;
  const char* source = whole ? "retention_curve.csv" : "retention.csv";
  int last_cycle = 0;
  for (const auto& r : records)
    last_cycle = std::max(last_cycle, r.cycle);
  Loop loop = extract_loop(records, last_cycle);
  for (const Material& m : options.materials) {
    const std::string& name = m.name;
    if (rank == 0) {
      io::manifest_add(dir, "materials/");
      io::manifest_add(dir, "materials/" + name + ".csv");
      std::filesystem::create_directories(dir + "/materials");
    }
    char preamble[320];
    std::snprintf(preamble, sizeof preamble,
                  "# %s: rho %g kg/m3, gamma %g N/m, d_mean %g m\n# rows: those of %s\n",
                  name.c_str(), m.rho, m.gamma, m.d_mean, source);
    auto table = io::CsvWriter::open_on_rank0(
        comm, dir + "/materials/" + name + ".csv",
        {"time", "phase", "cycle", "Sr", "psi_bar", "psi_Pa", "head_m", "Theta"}, true, preamble);
    if (table)
      for (const auto& r : records)
        table->write_row({r.time, std::string(transport::phase_name(r.phase)),
                          std::int64_t{r.cycle}, r.Sr, r.psi_bar, psi_si(r.psi_bar, m),
                          head_m(r.psi_bar, m), porosity * r.Sr});
    if (!options.measured.empty()) {
      const auto points =
          read_measurements(options.measured, m, options.Theta_min, options.Theta_max);
      const double r_wet = branch_correlation({loop.S_wet, loop.psi_wet}, points, kWetting);
      const double r_drain = branch_correlation({loop.S_drain, loop.psi_drain}, points, kDrainage);
      char buf[256];
      std::snprintf(buf, sizeof buf, "# r_c %s (loop %d): wetting %.3f, drainage %.3f (%s)",
                    name.c_str(), last_cycle, r_wet, r_drain, source);
      lines.push_back(buf);
    }
  }
  if (rank == 0 && !lines.empty()) {
    std::ofstream log(dir + "/run.log", std::ios::app);
    for (const auto& l : lines)
      log << l << '\n';
  }
  return lines;
}

} // namespace wetpack::scene
