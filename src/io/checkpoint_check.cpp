// Validation of a state snapshot's restart part before any packing work (see checkpoint.hpp):
// every value the restart reads is checked, per-grain and per-face datasets in blocks spread
// over the ranks.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/io/checkpoint.hpp"

namespace wetpack::io {
namespace {

namespace ds = state_dataset;

std::string format_17g(double v) {
  return format_g(v, 17);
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

void check_identity(H5File& f, const std::string& path, const CheckpointExpectation& e) {
  const std::int64_t n = f.read_int_attribute("/", "n_grains");
  if (n < 1 || n != f.row_count(ds::kGrainId) || n != f.row_count(ds::kWater) ||
      n != f.row_count(ds::kLastChange))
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

void check_scalars(H5File& f, const std::string& path) {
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
  real("inflow_cumulative", [](double v) { return std::isfinite(v); });
  real("recorder_path", [](double v) { return std::isfinite(v) && v >= 0.0; });
  if (f.has_attribute("/", "load_rate_volume")) // absent in snapshots written before it
    real("load_rate_volume", [](double v) { return std::isfinite(v) && v >= 0.0; });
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

/// Water and predictor per grain (their bound by the void volume needs the cells, which the
/// restart checks once it has rebuilt them); returns Σ V over all grains.
double check_grains(MPI_Comm comm, H5File& f, const std::string& path) {
  std::string problem;
  double sum = 0.0;
  for_my_rows(comm, f.row_count(ds::kGrainId), [&](std::int64_t b, std::int64_t e) {
    const auto id = f.read_rows<std::int64_t>(ds::kGrainId, b, e);
    const auto V = f.read_rows<double>(ds::kWater, b, e);
    const auto dV = f.read_rows<double>(ds::kLastChange, b, e);
    for (std::size_t k = 0; k < id.size() && problem.empty(); ++k) {
      const std::string grain = " of grain " + std::to_string(id[k]);
      if (!(std::isfinite(V[k]) && V[k] > 0.0))
        problem = path + ": " + ds::kWater + grain + " = " + format_17g(V[k]) +
                  " must lie strictly between 0 and the cell's void volume";
      else if (!std::isfinite(dV[k]))
        problem =
            path + ": " + ds::kLastChange + grain + " = " + format_17g(dV[k]) + " is out of range";
      sum += V[k];
    }
  });
  require_collective(comm, problem.empty(), problem);
  MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_DOUBLE, MPI_SUM, comm);
  return sum;
}

/// One directed face or bridge row: grains, angle and reference volume; "" if it is sound.
std::string face_problem(const std::string& path, const char* group, std::int64_t i, std::int64_t j,
                         double th, double Vr, const CheckpointExpectation& e) {
  const double tol = 1e-12;
  const std::string bridge = " of bridge " + std::to_string(i) + "-" + std::to_string(j);
  if (i == j)
    return path + ": " + group + bridge + " joins a grain to itself";
  if (!(std::isfinite(th) && th >= e.theta_min - tol && th <= e.theta_max + tol))
    return path + ": contact angle" + bridge + " = " + format_17g(th) +
           " rad lies outside this run's [" + format_17g(e.theta_min) + ", " +
           format_17g(e.theta_max) + "] (options -water_theta_min/max)";
  if (!(std::isfinite(Vr) && Vr >= 0.0))
    return path + ": " + group + bridge + " volume = " + format_17g(Vr) + " is out of range";
  return {};
}

void check_faces(MPI_Comm comm, H5File& f, const std::string& path,
                 const CheckpointExpectation& e) {
  std::string problem;
  const std::int64_t rows = f.row_count(ds::kBridgeI);
  if (rows != f.row_count(ds::kBridgeJ) || rows != f.row_count(ds::kBridgeTheta) ||
      rows != f.row_count(ds::kBridgeV) || rows != f.row_count(ds::kBridgeReverse))
    throw InputError(path + ": the bridge datasets (/bridges/i, j, theta, V, " +
                     std::string(ds::kBridgeReverse) + ") differ in length");
  for_my_rows(comm, rows, [&](std::int64_t b, std::int64_t end) {
    const auto i = f.read_rows<std::int64_t>(ds::kBridgeI, b, end);
    const auto j = f.read_rows<std::int64_t>(ds::kBridgeJ, b, end);
    const auto th = f.read_rows<double>(ds::kBridgeTheta, b, end);
    const auto Vr = f.read_rows<double>(ds::kBridgeV, b, end);
    const auto rev = f.read_rows<std::int32_t>(ds::kBridgeReverse, b, end);
    for (std::size_t k = 0; k < i.size() && problem.empty(); ++k) {
      problem = face_problem(path, "/bridges", i[k], j[k], th[k], Vr[k], e);
      if (problem.empty() && !(i[k] < j[k] && (rev[k] == 0 || rev[k] == 1)))
        problem = path + ": /bridges row " + std::to_string(b + static_cast<std::int64_t>(k)) +
                  " needs i < j and " + ds::kBridgeReverse + " 0 or 1";
    }
  });
  for_my_rows(comm, f.row_count(ds::kFaceI), [&](std::int64_t b, std::int64_t end) {
    const auto i = f.read_rows<std::int64_t>(ds::kFaceI, b, end);
    const auto j = f.read_rows<std::int64_t>(ds::kFaceJ, b, end);
    const auto th = f.read_rows<double>(ds::kFaceTheta, b, end);
    const auto Vr = f.read_rows<double>(ds::kFaceVref, b, end);
    for (std::size_t k = 0; k < i.size() && problem.empty(); ++k)
      problem = face_problem(path, "/restart/faces", i[k], j[k], th[k], Vr[k], e);
  });
  require_collective(comm, problem.empty(), problem);
}

/// The step records; returns them (checked).
std::vector<double> check_history(H5File& f, const std::string& path) {
  const auto rec = f.read_all<double>(ds::kRecords);
  const std::string name = ds::kRecords;
  if (rec.size() % kRecordColumns != 0)
    throw InputError(path + ": " + name + " has the wrong shape");
  for (std::size_t r = 0; r < rec.size(); r += kRecordColumns) {
    for (std::size_t c = 0; c < kRecordColumns; ++c)
      if (!std::isfinite(rec[r + c]))
        throw InputError(path + ": " + name + " row " + std::to_string(r / kRecordColumns) +
                         " holds " + format_17g(rec[r + c]));
    if (rec[r] < 0.0 || std::abs(rec[r + 1]) != 1.0 || rec[r + 2] < 0.0)
      throw InputError(path + ": " + name + " row " + std::to_string(r / kRecordColumns) +
                       " has a bad time, phase or cycle");
  }
  // The last record is the state itself (the restarted run's first row of retention.csv).
  const std::size_t n = rec.size();
  if (n == 0 || rec[n - kRecordColumns] != f.read_double_attribute("/", "time") ||
      rec[n - kRecordColumns + 1] != static_cast<double>(f.read_int_attribute("/", "direction")) ||
      rec[n - kRecordColumns + 2] != static_cast<double>(f.read_int_attribute("/", "cycle")))
    throw InputError(path + ": " + name + " does not end at the state's time, phase and cycle");
  return rec;
}

} // namespace

void validate_checkpoint(MPI_Comm comm, H5File& f, const std::string& path,
                         const CheckpointExpectation& e) {
  require_state_schema(f, path);
  check_identity(f, path, e);
  check_scalars(f, path);
  const double water = check_grains(comm, f, path);
  check_faces(comm, f, path, e);
  const std::vector<double> rec = check_history(f, path);
  if (f.exists(mech_dataset::kPosition)) {
    // A coupled run's restart tessellates at the positions in the geometry file: it must be there.
    const std::string geometry = state_geometry_path(f, path);
    if (!std::filesystem::exists(geometry))
      throw InputError(path + ": its geometry file " + geometry +
                       " is missing (keep it next to the snapshot)");
    const H5File g = H5File::open_read(comm, geometry);
    const std::int64_t n = f.row_count(ds::kGrainId);
    if (!g.exists("/grains/position") || g.row_count("/grains/position") != n ||
        !g.exists(ds::kGrainId) || g.row_count(ds::kGrainId) != n)
      throw InputError(geometry + ": does not hold the " + std::to_string(n) +
                       " grain positions of " + path);
  }
  // Water balance against the first record (the start of the run): columns water, inflow.
  const double w0 = rec[7], inflow0 = rec[8];
  const double inflow = f.read_double_attribute("/", "inflow_cumulative");
  if (!(w0 > 0.0 && std::abs(water - w0 - (inflow - inflow0)) <= 1e-6 * w0))
    throw InputError(path + ": the water balance does not hold (water " + format_17g(water) +
                     ", initial " + format_17g(w0) + ", cumulative inflow " +
                     format_17g(inflow - inflow0) + ")");
}

} // namespace wetpack::io
