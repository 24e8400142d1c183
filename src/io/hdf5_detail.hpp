// Private helpers shared by the HDF5 sources of wetpack::io: RAII handles over hid_t, error
// checks that name the file, and the HDF5 memory type of each element type.
#pragma once
#include <hdf5.h>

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

/// Throws RunError("FILE: HDF5 WHAT failed") if `id` is negative, else returns it.
inline hid_t check_id(hid_t id, const std::string& file, const char* what) {
  if (id < 0)
    throw RunError(file + ": HDF5 " + what + " failed");
  return id;
}

/// Throws RunError("FILE: HDF5 WHAT failed") if `status` is negative.
inline void check_status(herr_t status, const std::string& file, const char* what) {
  if (status < 0)
    throw RunError(file + ": HDF5 " + what + " failed");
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
