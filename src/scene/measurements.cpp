// Measured retention data: reading and normalisation (ψ̄ = ψ d̄/γ, S_eff = (Θ − Θ_min)/
// (Θ_max − Θ_min)), the per-branch Pearson correlation r_c of the paper's §"Comparison with
// experiments", and the Table 2 materials. See measurements.hpp for the CSV format.
#include "wetpack/scene/measurements.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "wetpack/core/error.hpp"

namespace wetpack::scene {
namespace {

std::string trim(const std::string& s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  const auto b = std::find_if(s.begin(), s.end(), not_space);
  const auto e = std::find_if(s.rbegin(), s.rend(), not_space).base();
  return b < e ? std::string(b, e) : std::string();
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream is(line);
  while (std::getline(is, field, ','))
    fields.push_back(trim(field));
  if (!line.empty() && line.back() == ',')
    fields.emplace_back(); // a trailing comma is an empty last field
  return fields;
}

std::string lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Index of the one column of `names` present in `header`; throws when none or several are.
std::size_t pick_column(const std::vector<std::string>& header,
                        const std::vector<std::string>& names, const std::string& path,
                        std::string& chosen) {
  std::optional<std::size_t> found;
  std::string list;
  for (const auto& name : names) {
    list += (list.empty() ? "" : ", ") + ("'" + name + "'");
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] != name)
        continue;
      if (found)
        throw InputError(path + ": header has more than one of the columns " + list +
                         " (give exactly one)");
      found = i;
      chosen = name;
    }
  }
  if (!found)
    throw InputError(path + ": header lacks a column " + list + " (give exactly one)");
  return *found;
}

double parse_value(const std::string& text, const std::string& column, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(x))
    throw InputError(where + ": " + column + " value '" + text + "' is not a finite number");
  return x;
}

} // namespace

double psi_si(double psi_bar, const Material& material) {
  return psi_bar * material.gamma / material.d_mean;
}

double head_m(double psi_bar, const Material& material) {
  return psi_si(psi_bar, material) / (material.rho * kGravity);
}

double psi_bar_from_si(double psi, const Material& material) {
  return psi * material.d_mean / material.gamma;
}

std::vector<MeasuredPoint> read_measurements(const std::string& path, const Material& material,
                                             double Theta_min, double Theta_max) {
  std::ifstream in(path);
  if (!in)
    throw InputError(path + ": cannot open measured-data file");

  std::vector<std::string> header;
  std::size_t col_psi = 0, col_water = 0, col_branch = 0;
  std::string psi_kind, water_kind;
  std::vector<MeasuredPoint> points;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    const std::string content = trim(line);
    if (content.empty() || content.front() == '#')
      continue;
    const std::string where = path + ":" + std::to_string(line_no);
    const auto fields = split_fields(content);

    if (header.empty()) {
      header = fields;
      col_psi = pick_column(header, {"psi", "head", "psi_bar"}, path, psi_kind);
      col_water = pick_column(header, {"S", "Theta"}, path, water_kind);
      std::string unused;
      col_branch = pick_column(header, {"branch"}, path, unused);
      if (water_kind == "Theta" &&
          !(std::isfinite(Theta_min) && std::isfinite(Theta_max) && Theta_max > Theta_min))
        throw InputError(path + ": column Theta needs Theta_max > Theta_min (got " +
                         std::to_string(Theta_min) + ", " + std::to_string(Theta_max) + ")");
      continue;
    }

    if (fields.size() != header.size())
      throw InputError(where + ": " + std::to_string(fields.size()) + " fields, header has " +
                       std::to_string(header.size()));
    MeasuredPoint p{};
    const std::string branch = lower(fields[col_branch]);
    if (branch == "wetting")
      p.branch = kWetting;
    else if (branch == "drainage")
      p.branch = kDrainage;
    else
      throw InputError(where + ": unknown branch '" + fields[col_branch] +
                       "' (expected 'wetting' or 'drainage')");

    const double suction = parse_value(fields[col_psi], psi_kind, where);
    if (psi_kind == "psi_bar")
      p.psi_bar = suction;
    else if (psi_kind == "psi")
      p.psi_bar = psi_bar_from_si(suction, material);
    else // head [m]
      p.psi_bar = psi_bar_from_si(suction * material.rho * kGravity, material);

    const double water = parse_value(fields[col_water], water_kind, where);
    p.S_eff = water_kind == "S" ? water : (water - Theta_min) / (Theta_max - Theta_min);
    points.push_back(p);
  }
  if (header.empty())
    throw InputError(path + ": no header line (expected e.g. 'head,Theta,branch')");
  if (points.empty())
    throw InputError(path + ": no data rows after the header");
  return points;
}

double branch_correlation(const Branch& simulated, std::span<const MeasuredPoint> measured,
                          int branch) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (simulated.S.size() != simulated.psi_bar.size())
    throw std::invalid_argument("branch_correlation: S and psi_bar differ in length");

  // Sorted simulated curve with equal S merged (mean ψ̄), so interpolation is single-valued.
  std::vector<std::pair<double, double>> raw;
  for (std::size_t i = 0; i < simulated.S.size(); ++i)
    if (std::isfinite(simulated.S[i]) && std::isfinite(simulated.psi_bar[i]))
      raw.emplace_back(simulated.S[i], simulated.psi_bar[i]);
  std::stable_sort(raw.begin(), raw.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < raw.size();) {
    std::size_t j = i;
    double sum = 0.0;
    for (; j < raw.size() && raw[j].first == raw[i].first; ++j)
      sum += raw[j].second;
    xs.push_back(raw[i].first);
    ys.push_back(sum / static_cast<double>(j - i));
    i = j;
  }
  if (xs.size() < 2)
    return nan;

  std::vector<double> meas, sim;
  for (const auto& p : measured) {
    if (p.branch != branch || !std::isfinite(p.S_eff) || !std::isfinite(p.psi_bar))
      continue;
    if (p.S_eff < xs.front() || p.S_eff > xs.back())
      continue;
    const auto k =
        static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), p.S_eff) - xs.begin());
    const std::size_t hi = std::min(k, xs.size() - 1), lo = hi - 1;
    const double t = (p.S_eff - xs[lo]) / (xs[hi] - xs[lo]);
    meas.push_back(p.psi_bar);
    sim.push_back(ys[lo] + t * (ys[hi] - ys[lo]));
  }
  const std::size_t n = meas.size();
  if (n < 3)
    return nan;

  double mean_m = 0.0, mean_s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mean_m += meas[i];
    mean_s += sim[i];
  }
  mean_m /= static_cast<double>(n);
  mean_s /= static_cast<double>(n);
  double cov = 0.0, var_m = 0.0, var_s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dm = meas[i] - mean_m, ds = sim[i] - mean_s;
    cov += dm * ds;
    var_m += dm * dm;
    var_s += ds * ds;
  }
  if (var_m <= 0.0 || var_s <= 0.0)
    return nan;
  return cov / std::sqrt(var_m * var_s);
}

std::vector<Material> table2_materials() {
  // Paper Table 2: ρ [kg/m³], γ [N/m], effective d̄ [mm → m], θ_min–θ_max [deg].
  return {
      {"heinse_profile", 1000.0, 0.073, 0.7e-3, 5.0, 60.0},
      {"heinse_turface", 1000.0, 0.073, 1.5e-3, 5.0, 60.0},
      {"heinse_mix", 1000.0, 0.073, 1.0e-3, 5.0, 60.0},
      {"dury_water", 1000.0, 0.07025, 0.27e-3, 5.0, 60.0},
      {"dury_butanol2", 996.0, 0.04405, 0.27e-3, 5.0, 60.0},
      {"dury_butanol6", 989.0, 0.03075, 0.27e-3, 5.0, 60.0},
      {"culligan_soltrol", 1000.0, 0.0378, 0.85e-3, 72.0, 105.0},
  };
}

const Material& find_material(const std::string& name) {
  static const std::vector<Material> table = table2_materials();
  for (const auto& m : table)
    if (m.name == name)
      return m;
  std::string names;
  for (const auto& m : table)
    names += (names.empty() ? "" : ", ") + m.name;
  throw InputError("unknown material '" + name + "' (valid: " + names + ")");
}

} // namespace wetpack::scene
