// Atomic output files: write "<path>.tmp", rename onto <path> when complete.
#include "wetpack/io/atomic_path.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "root_check.hpp"
#include "wetpack/core/error.hpp"

namespace wetpack::io {

using detail::throw_if_root_failed;

AtomicPath::AtomicPath(MPI_Comm comm, std::string final_path, bool overwrite)
    : comm_(comm), final_path_(std::move(final_path)), tmp_path_(final_path_ + kTmpSuffix) {
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  int status = 0;
  std::string message;
  if (rank == 0) {
    std::error_code ec;
    if (!overwrite && std::filesystem::exists(final_path_, ec)) {
      status = 1;
      message = final_path_ + ": file exists; refusing to overwrite it (ask for overwrite)";
    } else {
      std::filesystem::remove(tmp_path_, ec); // stale temporary of a crashed run
    }
  }
  throw_if_root_failed<InputError>(comm_, status, message);
}

AtomicPath::~AtomicPath() {
  if (committed_ || keep_tmp_)
    return;
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  if (rank == 0)
    std::remove(tmp_path_.c_str());
}

void AtomicPath::commit() {
  if (committed_)
    return;
  MPI_Barrier(comm_);
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  int status = 0;
  std::string message;
  if (rank == 0 && std::rename(tmp_path_.c_str(), final_path_.c_str()) != 0) {
    status = 1;
    message = final_path_ + ": cannot rename " + tmp_path_ + " onto it: " + std::strerror(errno);
  }
  keep_tmp_ = true; // until the rename is known to have succeeded
  throw_if_root_failed<OutputError>(comm_, status, message);
  committed_ = true;
}

} // namespace wetpack::io
