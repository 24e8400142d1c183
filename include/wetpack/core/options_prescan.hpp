// Checks of the command line and of the options files it names, made before PetscInitialize.
//
// PETSc reads every -options_file (and ~/.petscrc, ./.petscrc, ./petscrc, PETSC_OPTIONS)
// inside PetscInitialize, before wetpack can install its error handler: a missing file, a
// garbage line or a file that includes itself would end in a 20-line PETSc error stack or a
// segmentation fault. This pre-scan applies the same rules as PETSc 3.18's options-file
// reader (one option and at most one value per line, '#' starts a comment, "alias -a -b",
// double quotes group a value) and finds include cycles, so that such an input ends in one
// line naming the file and line. It needs neither PETSc nor MPI.
#pragma once
#include <string>
#include <vector>

namespace wetpack {

/// True for a token PETSc takes as an option name ("-name" or "--name" followed by a letter),
/// false for a value such as "-5" or "-.5".
bool is_option_key(const std::string& token);

/// Splits one options-file line as PETSc does: comment stripped, whitespace separated,
/// double quotes keep a value with spaces together (quotes removed).
std::vector<std::string> split_options_line(const std::string& line);

/// Checks the command line (argv[1..]), the PETSC_OPTIONS text `env_options` (may be null)
/// and every options file they name, recursively. Returns "" when PETSc will read them
/// without error, otherwise one line: "FILE:LINE: what is wrong" or "option -X: ...".
std::string prescan_options(int argc, const char* const* argv, const char* env_options);

} // namespace wetpack
