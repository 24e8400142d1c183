// summary.json of a run: the last complete loop's ψ̄ at S_r = 0.3, 0.5, 0.7 per branch and its
// area (loop_area.py's polyline definitions), solver counts, wall times per PETSc log stage,
// the sample and the options in force. Written once, at the end of the run.
#include "wetpack/scene/run_summary.hpp"

#include <sys/resource.h>

#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/io/xdmf.hpp"

namespace wetpack::scene {
namespace {

const char* const kStages[] = {"DEM",      "Tessellate", "Setup", "Bridges",
                               "Residual", "Jacobian",   "Solve", "Output"};
constexpr double kStageSr[] = {0.3, 0.5, 0.7};

/// Seconds PETSc has accumulated in the stage called `name` (0 if never registered).
double stage_seconds(const char* name) {
  PetscLogStage id = -1;
  if (PetscLogStageGetId(name, &id) != 0 || id < 0)
    return 0.0;
  PetscStageLog log = nullptr;
  if (PetscLogGetStageLog(&log) != 0 || !log || id >= log->numStages)
    return 0.0;
  return log->stageInfo[id].perfInfo.time;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char u[8];
      std::snprintf(u, sizeof u, "\\u%04x", c);
      out += u;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v))
    return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// "-name value" lines as a JSON object of strings (name without the dash).
std::string options_json(const std::string& resolved) {
  std::istringstream in(resolved);
  std::string line, out = "{";
  bool first = true;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != '-')
      continue;
    const std::size_t space = line.find(' ');
    const std::string name =
        line.substr(1, space == std::string::npos ? std::string::npos : space - 1);
    std::string value = space == std::string::npos ? "" : line.substr(space + 1);
    if (value == "\"\"")
      value.clear(); // the resolved list writes an empty text as ""

    out += (first ? "\n    " : ",\n    ") + json_string(name) + ": " + json_string(value);
    first = false;
  }
  return out + (first ? "}" : "\n  }");
}

/// Integral of ψ̄ dS_r along a polyline clipped to [a, b], oriented so that a branch monotone
/// in S_r gives the ordinary integral from a to b (loop_area.py's _integral).
double polyline_integral(const std::vector<double>& S, const std::vector<double>& psi, double a,
                         double b) {
  double total = 0.0;
  for (std::size_t k = 0; k + 1 < S.size(); ++k) {
    const double s0 = S[k], s1 = S[k + 1], p0 = psi[k], p1 = psi[k + 1];
    if (s0 == s1)
      continue;
    const double lo = std::max(std::min(s0, s1), a), hi = std::min(std::max(s0, s1), b);
    if (hi <= lo)
      continue;
    const double slope = (p1 - p0) / (s1 - s0);
    const double part = 0.5 * ((p0 + slope * (lo - s0)) + (p0 + slope * (hi - s0))) * (hi - lo);
    total += s1 > s0 ? part : -part;
  }
  return !S.empty() && S.back() < S.front() ? -total : total;
}

std::string loop_json(const std::vector<StepRecord>& records,
                      const std::vector<StepRecord>* curve) {
  auto loop = last_complete_loop(records);
  if (!loop)
    return "null";
  bool from_curve = false;
  loop = curve_loop_or(*loop, curve, from_curve);
  const char* from = from_curve ? "retention_curve.csv" : "retention.csv";
  const auto [dl, dh] = std::minmax_element(loop->S_drain.begin(), loop->S_drain.end());
  const auto [wl, wh] = std::minmax_element(loop->S_wet.begin(), loop->S_wet.end());
  std::ostringstream o;
  o << "{\n    \"cycle\": " << loop->cycle << ",\n    \"from\": " << json_string(from)
    << ",\n    \"area\": " << json_number(polyline_loop_area(*loop)) << ",\n    \"Sr_range\": ["
    << json_number(std::max(*dl, *wl)) << ", " << json_number(std::min(*dh, *wh))
    << "],\n    \"psi_bar\": [";
  for (std::size_t k = 0; k < std::size(kStageSr); ++k) {
    const double s = kStageSr[k];
    o << (k ? ",\n      " : "\n      ") << "{\"Sr\": " << json_number(s)
      << ", \"drainage\": " << json_number(psi_on_branch(loop->S_drain, loop->psi_drain, s))
      << ", \"wetting\": " << json_number(psi_on_branch(loop->S_wet, loop->psi_wet, s)) << "}";
  }
  o << "\n    ]\n  }";
  return o.str();
}

} // namespace

StageClock::StageClock() {
  for (const char* s : kStages)
    start_[s] = stage_seconds(s);
}

std::map<std::string, double> StageClock::elapsed(MPI_Comm comm) const {
  std::vector<double> t;
  for (const char* s : kStages)
    t.push_back(stage_seconds(s) - start_.at(s));
  MPI_Allreduce(MPI_IN_PLACE, t.data(), static_cast<int>(t.size()), MPI_DOUBLE, MPI_MAX, comm);
  std::map<std::string, double> out;
  for (std::size_t k = 0; k < t.size(); ++k)
    out[kStages[k]] = t[k];
  return out;
}

std::optional<Loop> last_complete_loop(const std::vector<StepRecord>& records) {
  int last_cycle = 0;
  for (const auto& r : records)
    last_cycle = std::max(last_cycle, r.cycle);
  for (int k = last_cycle; k >= 1; --k) {
    Loop loop = extract_loop(records, k);
    if (loop.S_drain.size() < 2 || loop.S_wet.size() < 2)
      continue;
    // The wetting branch is finished when a later cycle follows or it is back at the top.
    if (k < last_cycle || std::abs(loop.S_wet.back() - loop.S_drain.front()) <= 1e-4)
      return loop;
  }
  return std::nullopt;
}

double polyline_loop_area(const Loop& loop) {
  if (loop.S_drain.size() < 2 || loop.S_wet.size() < 2)
    return 0.0;
  const auto [dl, dh] = std::minmax_element(loop.S_drain.begin(), loop.S_drain.end());
  const auto [wl, wh] = std::minmax_element(loop.S_wet.begin(), loop.S_wet.end());
  const double a = std::max(*dl, *wl), b = std::min(*dh, *wh);
  if (!(b > a))
    return 0.0;
  return polyline_integral(loop.S_drain, loop.psi_drain, a, b) -
         polyline_integral(loop.S_wet, loop.psi_wet, a, b);
}

double psi_on_branch(const std::vector<double>& S, const std::vector<double>& psi, double s) {
  for (std::size_t k = 0; k + 1 < S.size(); ++k)
    if ((s - S[k]) * (s - S[k + 1]) <= 0.0 && S[k] != S[k + 1])
      return psi[k] + (psi[k + 1] - psi[k]) * (s - S[k]) / (S[k + 1] - S[k]);
  for (std::size_t k = 0; k < S.size(); ++k)
    if (S[k] == s)
      return psi[k];
  return std::numeric_limits<double>::quiet_NaN();
}

std::string run_summary_json(const std::vector<StepRecord>& records, const RunSummaryInfo& info) {
  long long newton = 0, krylov = 0, accepted = 0;
  for (const auto& r : records) {
    newton += r.snes_its, krylov += r.ksp_its;
    accepted += r.dt > 0.0 ? 1 : 0; // the first row is the state the run started from
  }
  std::ostringstream o;
  o << "{\n  \"schema\": \"wetpack-run-summary\",\n  \"version\": 1,\n  \"wetpack_version\": "
    << json_string(WETPACK_VERSION) << ",\n  \"git_commit\": " << json_string(io::build_commit())
    << ",\n  \"stop_reason\": " << json_string(info.stop_reason)
    << ",\n  \"sample\": {\"grains\": " << info.n_grains
    << ", \"porosity\": " << json_number(info.porosity)
    << ", \"mean_diameter\": " << json_number(info.mean_diameter)
    << "},\n  \"loop\": " << loop_json(records, info.curve) << ",\n  \"steps\": " << records.size()
    << ",\n  \"accepted_steps\": " << accepted << ",\n  \"newton_iterations\": " << newton
    << ",\n  \"krylov_iterations\": " << krylov << ",\n  \"failed_solves\": " << info.failed_solves;
  if (info.precheck_scaled >= 0)
    o << ",\n  \"precheck\": {\"scaled_updates\": " << info.precheck_scaled
      << ", \"chopped_cells\": " << info.precheck_chopped
      << ", \"unchopped_retries\": " << info.precheck_retries << "}";
  if (!records.empty())
    o << ",\n  \"final\": {\"time\": " << json_number(records.back().time)
      << ", \"Sr\": " << json_number(records.back().Sr)
      << ", \"psi_bar\": " << json_number(records.back().psi_bar)
      << ", \"cycle\": " << records.back().cycle << "}";
  o << ",\n  \"wall_seconds\": " << json_number(info.wall_seconds)
    << ",\n  \"stage_wall_seconds\": {";
  bool first = true;
  for (const auto& [name, t] : info.stage_seconds) {
    if (t <= 0.0)
      continue; // not entered during this run (the packing stages come before it)
    o << (first ? "" : ", ") << json_string(name) << ": " << json_number(t);
    first = false;
  }
  o << "}";
  if (info.peak_memory_total > 0.0)
    o << ",\n  \"peak_memory_bytes\": {\"total\": " << json_number(info.peak_memory_total)
      << ", \"max_rank\": " << json_number(info.peak_memory_max_rank) << "}";
  o << ",\n  \"options\": " << options_json(info.resolved_options) << "\n}\n";
  return o.str();
}

void write_run_summary(MPI_Comm comm, const std::string& dir,
                       const std::vector<StepRecord>& records, const RunSummaryInfo& info) {
  RunSummaryInfo with_memory = info;
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double mine = 1024.0 * static_cast<double>(ru.ru_maxrss); // Linux: kilobytes
  MPI_Allreduce(&mine, &with_memory.peak_memory_total, 1, MPI_DOUBLE, MPI_SUM, comm);
  MPI_Allreduce(&mine, &with_memory.peak_memory_max_rank, 1, MPI_DOUBLE, MPI_MAX, comm);
  io::write_text_file(comm, dir + "/summary.json", run_summary_json(records, with_memory), true);
}

} // namespace wetpack::scene
