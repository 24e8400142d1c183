// Typed access to the PETSc options database for wetpack's own options.
//
// Every wetpack option is read through an OptionReader, which (i) records its name, unit,
// default and help so that `-help` lists them all, (ii) validates the value type and choice
// lists at once, raising InputError that names the option, and (iii) lets main() detect a
// misspelt wetpack option before any work starts (`check_unknown`). Every numeric option has
// a range, checked in the type it is read in (integers as 64-bit, never wrapped), and an
// option that needs a value but was given none is refused instead of keeping its default.
#pragma once
#include <petscsys.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace wetpack {

/// Allowed values of a real option: [lo, hi], either end open. Infinite ends mean "no bound";
/// NaN and infinities are never accepted.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool contains(double v) const;
  /// Human-readable form, e.g. "(0, 1)" or ">= 0".
  std::string text() const;

  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static Range open_unit() { return {0.0, 1.0, true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range any() { return {}; }
};

/// Allowed values of an integer option: lo ≤ v ≤ hi.
struct IntRange {
  std::int64_t lo = std::numeric_limits<std::int64_t>::min();
  std::int64_t hi = std::numeric_limits<std::int64_t>::max();
  std::string text() const;
};

/// Reads wetpack options from PETSc's global options database (collective on `comm`).
class OptionReader {
public:
  explicit OptionReader(MPI_Comm comm);

  /// Starts a group in the `-help` listing, e.g. section("Packing").
  void section(const std::string& title);

  /// A real in `range` (InputError naming the option otherwise, or when no value is given).
  double real(const std::string& name, double fallback, const std::string& unit,
              const std::string& help, const Range& range);
  /// An integer in `range`, parsed as 64-bit (out-of-range values are refused, not wrapped).
  std::int64_t integer(const std::string& name, std::int64_t fallback, const std::string& help,
                       const IntRange& range);
  bool flag(const std::string& name, bool fallback, const std::string& help);
  std::string text(const std::string& name, const std::string& fallback, const std::string& help);
  /// A string restricted to `choices`; anything else is an InputError listing them.
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& choices, const std::string& help);
  /// A comma-separated list of reals, e.g. `-scene_theta 5,45,60`, each in `range`.
  std::vector<double> reals(const std::string& name, const std::vector<double>& fallback,
                            const std::string& unit, const std::string& help, const Range& range);

  /// True when the user set `name` (on the command line or in an options file).
  bool was_set(const std::string& name) const;
  /// True when `-help` was given.
  bool help_requested() const { return help_; }

  /// Every option read so far as `-name value` lines, for run.log and file provenance.
  std::string resolved() const;
  /// Replaces the resolved value of an option already read (a default that depends on other
  /// options, e.g. the coupled runs' step control), so that resolved() shows what the run uses.
  void set_resolved_real(const std::string& name, double value);

  /// Throws InputError for any set option that nothing has read so far and that PETSc does
  /// not read later (see late_petsc_option): a misspelt wetpack option (with a "did you
  /// mean" hint), a misspelt or unknown PETSc option, an option without the flow_ prefix.
  /// Call it once every wetpack option is read and the flow solver's options were probed.
  void check_unknown() const;

private:
  void record(const std::string& name, const std::string& value, const std::string& unit,
              const std::string& help, const std::string& fallback);
  /// The value given for -name: nullopt when not set; InputError when set without a value.
  std::optional<std::string> value_of(const std::string& name) const;

  MPI_Comm comm_;
  bool help_ = false;
  std::vector<std::string> names_;
  std::vector<std::string> values_;
};

/// True for options PETSc reads outside the flow solver's set-up and solve, at
/// PetscInitialize or PetscFinalize (-log_view, -options_left, -malloc_*, -memory_view, …):
/// they count as used although nothing has read them when check_unknown runs.
bool late_petsc_option(const std::string& name);

/// Names of set options that nothing used; prints them on rank 0. Returns how many.
int report_unused_options(MPI_Comm comm);

} // namespace wetpack
