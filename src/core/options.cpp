// OptionReader: typed, validated, self-documenting access to wetpack's options.
#include "wetpack/core/options.hpp"

#include <algorithm>
#include <cstdio>
#include <set>
#include <sstream>

#include "wetpack/core/error.hpp"

namespace wetpack {
namespace {

std::string dash(const std::string& name) { return "-" + name; }

std::string format_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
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

}  // namespace

OptionReader::OptionReader(MPI_Comm comm) : comm_(comm) {
  PetscBool has_help = PETSC_FALSE;
  WP_PETSC(PetscOptionsHasHelp(nullptr, &has_help));
  help_ = has_help == PETSC_TRUE;
}

void OptionReader::section(const std::string& title) {
  if (help_) WP_PETSC(PetscPrintf(comm_, "%s (wetpack) -------------------------\n", title.c_str()));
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

double OptionReader::real(const std::string& name, double fallback, const std::string& unit,
                          const std::string& help) {
  double value = fallback;
  PetscBool set = PETSC_FALSE;
  PetscErrorCode ierr = PetscOptionsGetReal(nullptr, nullptr, dash(name).c_str(), &value, &set);
  if (ierr) throw InputError("option -" + name + ": expected a real number");
  record(name, format_real(value), unit, help, format_real(fallback));
  return value;
}

PetscInt OptionReader::integer(const std::string& name, PetscInt fallback,
                               const std::string& help) {
  PetscInt value = fallback;
  PetscBool set = PETSC_FALSE;
  PetscErrorCode ierr = PetscOptionsGetInt(nullptr, nullptr, dash(name).c_str(), &value, &set);
  if (ierr) throw InputError("option -" + name + ": expected an integer");
  record(name, std::to_string(value), "", help, std::to_string(fallback));
  return value;
}

bool OptionReader::flag(const std::string& name, bool fallback, const std::string& help) {
  PetscBool value = fallback ? PETSC_TRUE : PETSC_FALSE;
  PetscBool set = PETSC_FALSE;
  PetscErrorCode ierr = PetscOptionsGetBool(nullptr, nullptr, dash(name).c_str(), &value, &set);
  if (ierr) throw InputError("option -" + name + ": expected true or false");
  record(name, value ? "true" : "false", "", help, fallback ? "true" : "false");
  return value == PETSC_TRUE;
}

std::string OptionReader::text(const std::string& name, const std::string& fallback,
                               const std::string& help) {
  char buf[PETSC_MAX_PATH_LEN] = {0};
  PetscBool set = PETSC_FALSE;
  PetscErrorCode ierr = PetscOptionsGetString(nullptr, nullptr, dash(name).c_str(), buf,
                                              sizeof buf, &set);
  if (ierr) throw InputError("option -" + name + ": could not read its value");
  std::string value = set ? std::string(buf) : fallback;
  record(name, value.empty() ? "\"\"" : value, "", help, fallback.empty() ? "\"\"" : fallback);
  return value;
}

std::string OptionReader::choice(const std::string& name, const std::string& fallback,
                                 const std::vector<std::string>& choices,
                                 const std::string& help) {
  std::string list;
  for (const auto& c : choices) {
    if (!list.empty()) list += '|';
    list += c;
  }
  std::string value = text(name, fallback, help + " (" + list + ")");
  if (std::find(choices.begin(), choices.end(), value) == choices.end())
    throw InputError("option -" + name + ": unknown value '" + value + "' (choose " + list + ")");
  return value;
}

std::vector<double> OptionReader::reals(const std::string& name,
                                        const std::vector<double>& fallback,
                                        const std::string& unit, const std::string& help) {
  std::vector<double> value(256);
  PetscInt n = static_cast<PetscInt>(value.size());
  PetscBool set = PETSC_FALSE;
  PetscErrorCode ierr =
      PetscOptionsGetRealArray(nullptr, nullptr, dash(name).c_str(), value.data(), &n, &set);
  if (ierr) throw InputError("option -" + name + ": expected a comma-separated list of reals");
  if (set) {
    if (n == 0) throw InputError("option -" + name + ": needs at least one value");
    value.resize(static_cast<std::size_t>(n));
  } else {
    value = fallback;
  }
  auto join = [](const std::vector<double>& v) {
    std::string s;
    for (double x : v) {
      if (!s.empty()) s += ',';
      s += format_real(x);
    }
    return s;
  };
  record(name, join(value), unit, help, join(fallback));
  return value;
}

std::string OptionReader::resolved() const {
  std::ostringstream out;
  for (std::size_t k = 0; k < names_.size(); ++k) out << '-' << names_[k] << ' ' << values_[k] << '\n';
  return out.str();
}

void OptionReader::check_unknown() const {
  std::set<std::string> prefixes;
  for (const auto& n : names_) prefixes.insert(n.substr(0, n.find('_')));
  PetscInt n_left = 0;
  char** left_names = nullptr;
  char** left_values = nullptr;
  WP_PETSC(PetscOptionsLeftGet(nullptr, &n_left, &left_names, &left_values));
  std::string bad;
  for (PetscInt k = 0; k < n_left && bad.empty(); ++k) {
    std::string name = left_names[k];
    if (prefixes.count(name.substr(0, name.find('_'))) &&
        std::find(names_.begin(), names_.end(), name) == names_.end())
      bad = name;
  }
  WP_PETSC(PetscOptionsLeftRestore(nullptr, &n_left, &left_names, &left_values));
  if (bad.empty()) return;
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& n : names_) {
    std::size_t d = edit_distance(bad, n);
    if (d < best_d) best_d = d, best = n;
  }
  std::string hint = best_d <= 3 ? " (did you mean -" + best + "?)" : " (see -help)";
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
    if (name == "options_left" || name == "log_view" || name == "options_file" ||
        name.rfind("malloc", 0) == 0 || name == "no_signal_handler")
      continue;
    ++count;
    WP_PETSC(PetscFPrintf(comm, PETSC_STDERR, "wetpack: error: option -%s%s%s was given but never used\n",
                         names[k], values[k] ? " " : "", values[k] ? values[k] : ""));
  }
  WP_PETSC(PetscOptionsLeftRestore(nullptr, &n_left, &names, &values));
  return count;
}

}  // namespace wetpack
