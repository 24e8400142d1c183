// Private helpers shared by the HDF5 sources of wetpack::io: RAII handles over hid_t, error
// checks that name the file, and the HDF5 memory type of each element type.
#pragma once
#include <hdf5.h>

#include <cerrno>
#include <cstdint>
#include <string>
#include <type_traits>

#include "wetpack/core/error.hpp"

namespace wetpack::io::detail {

static_assert(std::is_same_v<hid_t, std::int64_t>, "H5File stores hid_t as int64 (HDF5 >= 1.10)");

/// Owns one HDF5 identifier and closes it with the matching H5?close on destruction.
class Handle {
public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = -1;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && closer_)
      closer_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

/// Turns HDF5's automatic error-stack printing off for good (idempotent): every failure is
/// reported as one exception message instead (failure_message).
inline void silence_errors() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

/// The most specific description on HDF5's current error stack ("" when empty).
inline std::string innermost_error() {
  std::string text;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
        if (n == 0 && e && e->desc)
          *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &text);
  return text;
}

/// Why a call on `file` failed, from errno (`saved_errno`, as the failing call left it) when it
/// names a file-system condition, else from the free space of the file's directory (a full
/// disk that the MPI-IO layer reported without errno), else from HDF5's innermost error.
std::string failure_reason(const std::string& file, int saved_errno);

/// One-line message "FILE: HDF5 WHAT failed: REASON".
inline std::string failure_message(const std::string& file, const char* what, int saved_errno) {
  return file + ": HDF5 " + what + " failed: " + failure_reason(file, saved_errno);
}

/// Test-only fault injection: true for every dataset write after the first N of this process
/// when the environment sets WETPACK_TEST_ENOSPC_AFTER=N (read once); such a write fails as if
/// the disk were full (ENOSPC). Every rank counts the same collective writes.
bool test_enospc_due();

/// Throws OutputError(failure_message) if `id` is negative, else returns it.
inline hid_t check_id(hid_t id, const std::string& file, const char* what) {
  const int saved = errno;
  if (id < 0)
    throw OutputError(failure_message(file, what, saved));
  return id;
}

/// Throws OutputError(failure_message) if `status` is negative.
inline void check_status(herr_t status, const std::string& file, const char* what) {
  const int saved = errno;
  if (status < 0)
    throw OutputError(failure_message(file, what, saved));
}

/// Suppresses HDF5's automatic error-stack printing for the lifetime of the object (used
/// where a failure is expected and reported as an exception instead).
class QuietErrors {
public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// Native HDF5 memory type of an element type.
template <class T> hid_t native_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else
    return H5T_NATIVE_INT32;
}

} // namespace wetpack::io::detail
