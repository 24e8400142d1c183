// Atomic replacement of an output file: the data go to "<path>.tmp" and only a complete file
// is renamed onto <path> (rename(2) is atomic on POSIX file systems), so a crash or an error
// leaves either the previous good file or nothing at <path>, never a half-written one.
// An existing <path> is only replaced when the caller asks for it (overwrite = true).
#pragma once
#include <mpi.h>

#include <string>

namespace wetpack::io {

/// Suffix of the temporary file an atomic output is written to.
inline constexpr const char* kTmpSuffix = ".tmp";

/// Guards one atomic output file written by all ranks of `comm` (or by rank 0 only, with
/// MPI_COMM_SELF on rank 0). Construction and commit() are collective; file-system work is
/// done by rank 0 of `comm` and its outcome broadcast, so every rank throws or none does.
class AtomicPath {
public:
  /// Throws InputError naming `final_path` if it exists and `overwrite` is false. A stale
  /// "<final_path>.tmp" left by a crashed run is removed.
  AtomicPath(MPI_Comm comm, std::string final_path, bool overwrite = false);
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;
  /// Removes the temporary file (rank 0) unless commit() succeeded. Not collective.
  ~AtomicPath();

  /// Path to write to: final_path() + ".tmp".
  const std::string& tmp_path() const { return tmp_path_; }
  /// Path the file gets on commit().
  const std::string& final_path() const { return final_path_; }
  bool committed() const { return committed_; }

  /// Renames tmp_path() onto final_path() after all ranks arrive (the writer must have
  /// closed the file). Throws RunError naming both paths if the rename fails; the
  /// temporary file is then kept so its data can be recovered by hand.
  void commit();

private:
  MPI_Comm comm_; // not owned
  std::string final_path_;
  std::string tmp_path_;
  bool committed_ = false;
  bool keep_tmp_ = false; // rename failed: leave the data in tmp_path_
};

} // namespace wetpack::io
