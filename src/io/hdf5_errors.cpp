// One-line reasons for HDF5 failures (errno, free disk space, HDF5's innermost error) and the
// test-only full-disk hook WETPACK_TEST_ENOSPC_AFTER=N (the first N dataset writes of the
// process succeed, every later one fails with ENOSPC), so tests can fill the "disk" at a
// chosen snapshot without a real full file system.
#include <sys/statvfs.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "hdf5_detail.hpp"

namespace wetpack::io::detail {

std::string failure_reason(const std::string& file, int saved_errno) {
  switch (saved_errno) {
  case ENOSPC:
  case EDQUOT:
  case EIO:
  case EROFS:
  case EFBIG:
  case EACCES:
  case EISDIR:
    return std::strerror(saved_errno);
  default:
    break;
  }
  // The MPI-IO driver reports a short write without errno; a directory without free blocks
  // is a full disk.
  std::filesystem::path dir = std::filesystem::path(file).parent_path();
  if (dir.empty())
    dir = ".";
  struct statvfs fs {};
  if (::statvfs(dir.c_str(), &fs) == 0 &&
      static_cast<double>(fs.f_bavail) * static_cast<double>(fs.f_frsize) < 65536.0)
    return std::strerror(ENOSPC);
  const std::string inner = innermost_error();
  return inner.empty() ? std::string("unknown HDF5 error") : inner;
}

bool test_enospc_due() {
  // Test-only: read once; unset (the normal case) costs one comparison per write.
  static const long long limit = [] {
    const char* text = std::getenv("WETPACK_TEST_ENOSPC_AFTER");
    return text && *text ? std::atoll(text) : -1LL;
  }();
  static long long writes = 0;
  if (limit < 0)
    return false;
  return ++writes > limit;
}

} // namespace wetpack::io::detail
