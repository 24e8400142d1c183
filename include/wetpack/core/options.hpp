// Typed access to the PETSc options database for wetpack's own options.
//
// Every wetpack option is read through an OptionReader, which (i) records its name, unit,
// default and help so that `-help` lists them all, (ii) validates the value type and choice
// lists at once, raising InputError that names the option, and (iii) lets main() detect a
// misspelt wetpack option before any work starts (`check_unknown`). PETSc's own options are
// read late by PETSc objects; those nothing used are reported at the end (`report_unused`).
#pragma once
#include <petscsys.h>

#include <string>
#include <vector>

namespace wetpack {

/// Reads wetpack options from PETSc's global options database (collective on `comm`).
class OptionReader {
 public:
  explicit OptionReader(MPI_Comm comm);

  /// Starts a group in the `-help` listing, e.g. section("Packing").
  void section(const std::string& title);

  double real(const std::string& name, double fallback, const std::string& unit,
              const std::string& help);
  PetscInt integer(const std::string& name, PetscInt fallback, const std::string& help);
  bool flag(const std::string& name, bool fallback, const std::string& help);
  std::string text(const std::string& name, const std::string& fallback,
                   const std::string& help);
  /// A string restricted to `choices`; anything else is an InputError listing them.
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& choices, const std::string& help);
  /// A comma-separated list of reals, e.g. `-scene_theta 5,45,60`.
  std::vector<double> reals(const std::string& name, const std::vector<double>& fallback,
                            const std::string& unit, const std::string& help);

  /// True when the user set `name` (on the command line or in an options file).
  bool was_set(const std::string& name) const;
  /// True when `-help` was given.
  bool help_requested() const { return help_; }

  /// Every option read so far as `-name value` lines, for run.log and file provenance.
  std::string resolved() const;

  /// Throws InputError for a set option that starts with a wetpack group prefix (the part
  /// before the first '_' of any option read so far) but that wetpack never read: a typo.
  void check_unknown() const;

 private:
  void record(const std::string& name, const std::string& value, const std::string& unit,
              const std::string& help, const std::string& fallback);

  MPI_Comm comm_;
  bool help_ = false;
  std::vector<std::string> names_;
  std::vector<std::string> values_;
};

/// Names of set options that nothing used; prints them on rank 0. Returns how many.
int report_unused_options(MPI_Comm comm);

}  // namespace wetpack
