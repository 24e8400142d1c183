// The manifest of an output directory: `wetpack-manifest.txt` lists, one relative path a
// line, every file and directory wetpack wrote there (directories end in '/'); its first line
// is kManifestHeader. A directory is wetpack's only when it holds a manifest, and -overwrite
// removes only what the manifest lists (sub-directories with a manifest of their own are
// cleared by theirs), so a user's own files in an output directory survive. Entries are
// appended before each file is created, so a crash never leaves an unlisted file. Rank-0
// functions: no MPI inside.
#pragma once
#include <string>
#include <vector>

namespace wetpack::io {

inline constexpr const char* kManifestName = "wetpack-manifest.txt";
inline constexpr const char* kManifestHeader =
    "# wetpack output manifest 1: what wetpack wrote here; -overwrite removes only these";

/// Appends `relative` (a path inside `dir`; a directory ends in '/') to dir's manifest,
/// creating the manifest when it does not exist. Call on the rank that writes the file.
void manifest_add(const std::string& dir, const std::string& relative);

/// The entries of dir's manifest; empty when there is none or it is not a wetpack manifest.
std::vector<std::string> manifest_entries(const std::string& dir);

/// True when `dir` holds a wetpack manifest.
bool has_manifest(const std::string& dir);

/// Why `dir` may not be used as an output directory ("" when it may): a symbolic link, a
/// file, a directory without a manifest, one with a manifest but no `overwrite`, or one that
/// -overwrite would clear of a file listed in `keep` (e.g. the -initial_state snapshot).
/// Changes nothing.
std::string output_dir_problem(const std::string& dir, bool overwrite,
                               const std::vector<std::string>& keep);

/// Removes what dir's manifest lists (files, then directories left empty, deepest first) and
/// the manifest itself; never follows a symbolic link. Returns "" or what went wrong.
std::string clear_output_dir(const std::string& dir);

} // namespace wetpack::io
