// OptionReader: typed, validated, self-documenting access to wetpack's options.
#include "wetpack/core/options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"

namespace wetpack {
namespace {

std::string dash(const std::string& name) {
  return "-" + name;
}

std::string format_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// Parses a whole string as a finite real; nullopt otherwise.
std::optional<double> parse_real(const std::string& s) {
  if (s.empty())
    return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || errno == ERANGE || !std::isfinite(v))
    return std::nullopt;
  return v;
}

/// Parses a whole string as a 64-bit integer ("1e6" style is accepted when exact); nullopt
/// when it is not one or does not fit.
std::optional<std::int64_t> parse_integer(const std::string& s) {
  if (s.empty())
    return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (*end == '\0') {
    if (errno == ERANGE)
      return std::nullopt;
    return static_cast<std::int64_t>(v);
  }
  const auto r = parse_real(s);
  if (!r || *r != std::floor(*r) || std::abs(*r) > 9.0e18)
    return std::nullopt;
  return static_cast<std::int64_t>(*r);
}

std::string range_error(const std::string& name, const std::string& value,
                        const std::string& allowed) {
  return "option -" + name + " " + value + ": must be " + allowed;
}

} // namespace

bool Range::contains(double v) const {
  if (!std::isfinite(v))
    return false;
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

std::string Range::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return std::string(lo_open ? "in (" : "in [") + format_real(lo) + ", " + format_real(hi) +
           (hi_open ? ")" : "]");
  if (has_lo)
    return std::string(lo_open ? "> " : ">= ") + format_real(lo);
  if (has_hi)
    return std::string(hi_open ? "< " : "<= ") + format_real(hi);
  return "a finite number";
}

std::string IntRange::text() const {
  const bool has_lo = lo != std::numeric_limits<std::int64_t>::min();
  const bool has_hi = hi != std::numeric_limits<std::int64_t>::max();
  if (has_lo && has_hi)
    return "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (has_lo)
    return "an integer >= " + std::to_string(lo);
  if (has_hi)
    return "an integer <= " + std::to_string(hi);
  return "an integer";
}

OptionReader::OptionReader(MPI_Comm comm) : comm_(comm) {
  PetscBool has_help = PETSC_FALSE;
  WP_PETSC(PetscOptionsHasHelp(nullptr, &has_help));
  help_ = has_help == PETSC_TRUE;
}

void OptionReader::section(const std::string& title) {
  if (help_)
    WP_PETSC(PetscPrintf(comm_, "%s (wetpack) -------------------------\n", title.c_str()));
}

void OptionReader::record(const std::string& name, const std::string& value,
                          const std::string& unit, const std::string& help,
                          const std::string& fallback) {
  names_.push_back(name);
  values_.push_back(value);
  if (help_) {
    std::string u = unit.empty() ? "" : " [" + unit + "]";
    WP_PETSC(PetscPrintf(comm_, "  -%s <%s>: %s%s (default %s)\n", name.c_str(), value.c_str(),
                         help.c_str(), u.c_str(), fallback.c_str()));
  }
}

bool OptionReader::was_set(const std::string& name) const {
  PetscBool set = PETSC_FALSE;
  WP_PETSC(PetscOptionsHasName(nullptr, nullptr, dash(name).c_str(), &set));
  return set == PETSC_TRUE;
}

std::optional<std::string> OptionReader::value_of(const std::string& name) const {
  const char* value = nullptr;
  PetscBool set = PETSC_FALSE;
  WP_PETSC(PetscOptionsFindPair(nullptr, nullptr, dash(name).c_str(), &value, &set));
  if (!set)
    return std::nullopt;
  if (!value || !*value)
    throw InputError("option -" + name + " needs a value");
  return std::string(value);
}

double OptionReader::real(const std::string& name, double fallback, const std::string& unit,
                          const std::string& help, const Range& range) {
  double value = fallback;
  if (const auto given = value_of(name)) {
    const auto v = parse_real(*given);
    if (!v)
      throw InputError("option -" + name + " " + *given + ": expected a real number");
    if (!range.contains(*v))
      throw InputError(range_error(name, *given, range.text()));
    value = *v;
  }
  record(name, format_real(value), unit, help + " (" + range.text() + ")", format_real(fallback));
  return value;
}

std::int64_t OptionReader::integer(const std::string& name, std::int64_t fallback,
                                   const std::string& help, const IntRange& range) {
  std::int64_t value = fallback;
  if (const auto given = value_of(name)) {
    const auto v = parse_integer(*given);
    if (!v || *v < range.lo || *v > range.hi)
      throw InputError(range_error(name, *given, range.text()));
    value = *v;
  }
  record(name, std::to_string(value), "", help + " (" + range.text() + ")",
         std::to_string(fallback));
  return value;
}

bool OptionReader::flag(const std::string& name, bool fallback, const std::string& help) {
  PetscBool value = fallback ? PETSC_TRUE : PETSC_FALSE;
  PetscBool set = PETSC_FALSE;
  PetscErrorCode ierr = PetscOptionsGetBool(nullptr, nullptr, dash(name).c_str(), &value, &set);
  if (ierr)
    throw InputError("option -" + name + ": expected true or false");
  record(name, value ? "true" : "false", "", help, fallback ? "true" : "false");
  return value == PETSC_TRUE;
}

std::string OptionReader::text(const std::string& name, const std::string& fallback,
                               const std::string& help) {
  const auto given = value_of(name);
  if (given && given->size() >= PETSC_MAX_PATH_LEN)
    throw InputError("option -" + name + ": value longer than " +
                     std::to_string(PETSC_MAX_PATH_LEN - 1) + " characters");
  std::string value = given ? *given : fallback;
  record(name, value.empty() ? "\"\"" : value, "", help, fallback.empty() ? "\"\"" : fallback);
  return value;
}

std::string OptionReader::choice(const std::string& name, const std::string& fallback,
                                 const std::vector<std::string>& choices, const std::string& help) {
  std::string list;
  for (const auto& c : choices) {
    if (!list.empty())
      list += '|';
    list += c;
  }
  std::string value = text(name, fallback, help + " (" + list + ")");
  if (std::find(choices.begin(), choices.end(), value) == choices.end())
    throw InputError("option -" + name + ": unknown value '" + value + "' (choose " + list + ")");
  return value;
}

std::vector<double> OptionReader::reals(const std::string& name,
                                        const std::vector<double>& fallback,
                                        const std::string& unit, const std::string& help,
                                        const Range& range) {
  std::vector<double> value = fallback;
  if (const auto given = value_of(name)) {
    value.clear();
    std::string item;
    std::istringstream in(*given);
    while (std::getline(in, item, ',')) {
      const auto v = parse_real(item);
      if (!v)
        throw InputError("option -" + name + " " + *given +
                         ": expected a comma-separated list of reals");
      if (!range.contains(*v))
        throw InputError(range_error(name, *given, "a list of values " + range.text()));
      value.push_back(*v);
    }
    if (value.empty())
      throw InputError("option -" + name + " needs at least one value");
  }
  auto join = [](const std::vector<double>& v) {
    std::string s;
    for (double x : v) {
      if (!s.empty())
        s += ',';
      s += format_real(x);
    }
    return s;
  };
  record(name, join(value), unit, help + " (" + range.text() + ")", join(fallback));
  return value;
}

void OptionReader::set_resolved_real(const std::string& name, double value) {
  for (std::size_t k = 0; k < names_.size(); ++k)
    if (names_[k] == name)
      values_[k] = format_real(value);
}

std::string OptionReader::resolved() const {
  std::ostringstream out;
  for (std::size_t k = 0; k < names_.size(); ++k)
    out << '-' << names_[k] << ' ' << values_[k] << '\n';
  return out.str();
}

bool late_petsc_option(const std::string& name) {
  // Read by PetscFinalize (or by PetscInitialize without marking them used).
  static const std::set<std::string> late = {"options_left", "options_view",      "memory_view",
                                             "objects_dump", "no_signal_handler", "options_file",
                                             "skip_petscrc"};
  return late.count(name) || name.rfind("malloc", 0) == 0 || name.rfind("log_", 0) == 0 ||
         name.rfind("options_monitor", 0) == 0;
}

void OptionReader::check_unknown() const {
  PetscInt n_left = 0;
  char** left_names = nullptr;
  char** left_values = nullptr;
  WP_PETSC(PetscOptionsLeftGet(nullptr, &n_left, &left_names, &left_values));
  std::string bad;
  for (PetscInt k = 0; k < n_left && bad.empty(); ++k)
    if (!late_petsc_option(left_names[k]))
      bad = left_names[k];
  WP_PETSC(PetscOptionsLeftRestore(nullptr, &n_left, &left_names, &left_values));
  for (const char* name :
       {"-options_left", "-options_view", "-memory_view", "-objects_dump", "-malloc_dump"}) {
    PetscBool value = PETSC_FALSE, set = PETSC_FALSE;
    if (PetscOptionsGetBool(nullptr, nullptr, name, &value, &set)) {
      PetscOptionsClearValue(nullptr, name); // PetscFinalize would read it again and fail
      throw InputError(std::string("option ") + name + ": expected true or false");
    }
  }
  if (bad.empty())
    return;
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& n : names_) {
    std::size_t d = edit_distance(bad, n);
    if (d < best_d)
      best_d = d, best = n;
  }
  const bool solver_like = bad.rfind("snes_", 0) == 0 || bad.rfind("ksp_", 0) == 0 ||
                           bad.rfind("pc_", 0) == 0 || bad.rfind("mat_", 0) == 0;
  std::string hint;
  if (best_d <= 3 && best_d < bad.size())
    hint = " (did you mean -" + best + "?)";
  else if (solver_like)
    hint = " (the flow solver's options carry the prefix flow_: -flow_" + bad + ")";
  else if (bad.rfind("flow_", 0) == 0)
    hint = " (the flow solver does not read it: see -help)";
  else
    hint = " (see -help)";
  throw InputError("unknown option -" + bad + hint);
}

int report_unused_options(MPI_Comm comm) {
  PetscInt n_left = 0;
  char** names = nullptr;
  char** values = nullptr;
  WP_PETSC(PetscOptionsLeftGet(nullptr, &n_left, &names, &values));
  int count = 0;
  for (PetscInt k = 0; k < n_left; ++k) {
    std::string name = names[k];
    // Options PETSc consumes itself at start-up or finalisation are not the user's mistake.
    if (late_petsc_option(name))
      continue;
    ++count;
    WP_PETSC(PetscFPrintf(comm, PETSC_STDERR,
                          "wetpack: error: option -%s%s%s was given but never used\n", names[k],
                          values[k] ? " " : "", values[k] ? values[k] : ""));
  }
  WP_PETSC(PetscOptionsLeftRestore(nullptr, &n_left, &names, &values));
  return count;
}

} // namespace wetpack
