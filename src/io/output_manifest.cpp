// Output-directory manifest (see the header).
#include "wetpack/io/output_manifest.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "wetpack/io/atomic_path.hpp"

namespace wetpack::io {
namespace {

namespace fs = std::filesystem;

fs::path manifest_path(const std::string& dir) {
  return fs::path(dir) / kManifestName;
}

/// Canonical form of an existing path, or the lexically normal absolute form.
std::string normal(const std::string& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return (ec ? fs::absolute(p).lexically_normal() : c).string();
}

/// Every file the manifest of `dir` (and those of its listed sub-directories) would remove.
void listed_files(const std::string& dir, std::vector<std::string>& out) {
  for (const auto& e : manifest_entries(dir)) {
    const fs::path p = fs::path(dir) / e;
    if (!e.empty() && e.back() == '/') {
      if (has_manifest(p.string()))
        listed_files(p.string(), out);
    } else {
      out.push_back(normal(p.string()));
    }
  }
}

} // namespace

void manifest_add(const std::string& dir, const std::string& relative) {
  const fs::path m = manifest_path(dir);
  std::error_code ec;
  const bool fresh = !fs::exists(m, ec);
  std::ofstream out(m, std::ios::app);
  if (fresh)
    out << kManifestHeader << '\n';
  out << relative << '\n';
}

std::vector<std::string> manifest_entries(const std::string& dir) {
  std::ifstream in(manifest_path(dir));
  std::string line;
  std::vector<std::string> entries;
  if (!std::getline(in, line) || line != kManifestHeader)
    return entries;
  while (std::getline(in, line))
    if (!line.empty() && line.find("..") == std::string::npos && line[0] != '/')
      entries.push_back(line);
  return entries;
}

bool has_manifest(const std::string& dir) {
  std::ifstream in(manifest_path(dir));
  std::string line;
  return std::getline(in, line) && line == kManifestHeader;
}

std::string output_dir_problem(const std::string& dir, bool overwrite,
                               const std::vector<std::string>& keep) {
  std::error_code ec;
  const fs::path p(dir);
  if (fs::is_symlink(p, ec))
    return "output directory " + dir + " is a symbolic link; refusing to write through it";
  if (!fs::exists(p, ec))
    return "";
  if (!fs::is_directory(p, ec))
    return "output directory " + dir + " exists and is not a directory";
  if (!has_manifest(dir)) {
    if (fs::is_empty(p, ec))
      return "";
    return "output directory " + dir + " exists and was not written by this wetpack (no " +
           kManifestName + "); choose another -output_dir";
  }
  if (!overwrite)
    return "output directory " + dir +
           " exists; pass -overwrite to replace it or choose -output_dir";
  std::vector<std::string> doomed;
  listed_files(dir, doomed);
  for (const auto& k : keep)
    if (!k.empty() && std::find(doomed.begin(), doomed.end(), normal(k)) != doomed.end())
      return "-overwrite would delete " + k +
             ", which this run reads; copy it elsewhere or choose another -output_dir";
  return "";
}

std::string clear_output_dir(const std::string& dir) {
  std::vector<std::string> dirs;
  std::error_code ec;
  for (const auto& e : manifest_entries(dir)) {
    const bool is_dir = !e.empty() && e.back() == '/';
    const fs::path p = fs::path(dir) / (is_dir ? e.substr(0, e.size() - 1) : e);
    if (is_dir) {
      if (fs::is_symlink(p, ec))
        continue; // a listed directory replaced by a link: leave it
      if (has_manifest(p.string())) {
        const std::string problem = clear_output_dir(p.string());
        if (!problem.empty())
          return problem;
      }
      dirs.push_back(p.string());
      continue;
    }
    // A listed file that is gone already (removed by hand, or never written because the
    // run failed first) is no error: only a failed removal is.
    const bool present = fs::is_symlink(p, ec) || fs::is_regular_file(p, ec);
    ec.clear();
    if (present)
      fs::remove(p, ec); // a link itself, never its target
    if (ec)
      return "cannot remove " + p.string() + ": " + ec.message();
    fs::remove(p.string() + kTmpSuffix, ec); // temporary of an interrupted write
  }
  // Deepest directories first; a directory that still holds a user's file stays.
  std::sort(dirs.begin(), dirs.end(),
            [](const auto& a, const auto& b) { return a.size() > b.size(); });
  for (const auto& d : dirs)
    if (fs::is_directory(d, ec) && fs::is_empty(d, ec))
      fs::remove(d, ec);
  fs::remove(manifest_path(dir), ec);
  return "";
}

} // namespace wetpack::io
