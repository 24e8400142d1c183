// Figs. 4–5 (MODEL.md §7): without gravity ψ̄ is scale-free, so one dimensionless run serves
// every Table 2 material; this converts it per material to SI (matric head ψ/(ρg) in metres,
// suction in Pa, water content Θ = φ S_r) and, when measured data are given, reports the
// per-branch correlation r_c of the last loop against them.
#pragma once
#include <mpi.h>

#include <string>
#include <vector>

#include "wetpack/scene/measurements.hpp"
#include "wetpack/scene/scan_controller.hpp"

namespace wetpack::scene {

struct MaterialOptions {
  std::vector<Material> materials; ///< Table 2 materials and the user's own, in option order
  std::string measured;            ///< measured-data CSV (optional)
  double Theta_min = 0.32, Theta_max = 0.75; ///< for a measured Θ column (Fig. 4d values)
};

/// Reads -scene_materials (comma-separated Table 2 names), the user's own material
/// (-material_d_mean [m], -material_gamma [N/m], -material_rho [kg/m³], -material_name; defined
/// when -material_d_mean is given), -scene_measured and -scene_theta_range. InputError naming
/// the option on a bad value.
MaterialOptions read_material_options(OptionReader& opts);

/// Writes DIR/materials/<name>.csv for every material (Table 2 or own) and, with measured data,
/// appends the per-branch r_c of the last loop to DIR/run.log and returns them as text lines.
/// The tables and r_c are of `curve` (the steps and the points inside them,
/// ScanController::curve_records) when it spans the records' whole run, else of `records`; the
/// preamble names which. Rank 0 writes.
std::vector<std::string> write_material_tables(MPI_Comm comm, const std::string& dir,
                                               const std::vector<StepRecord>& records,
                                               const std::vector<StepRecord>& curve,
                                               const MaterialOptions& options, double porosity);

} // namespace wetpack::scene
