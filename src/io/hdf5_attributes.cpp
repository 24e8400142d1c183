// Attributes of H5File objects: fixed-length strings and scalar doubles / int64 on the file
// root, a group or a dataset. Strings written by other tools as variable-length (h5py's
// default) are read as well.
#include <cstdlib>
#include <vector>

#include "hdf5_detail.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/io/hdf5_file.hpp"

namespace wetpack::io {

using detail::check_id;
using detail::check_status;
using detail::Handle;

namespace {

std::string absolute(const std::string& p) {
  return (!p.empty() && p[0] == '/') ? p : "/" + p;
}

} // namespace

std::int64_t H5File::open_object(const std::string& object) const {
  const std::string name = absolute(object);
  if (!exists(name))
    throw InputError(where(name) + ": no such group or dataset");
  return checked(H5Oopen(id_, name.c_str(), H5P_DEFAULT), "H5Oopen");
}

bool H5File::has_attribute(const std::string& object, const std::string& name) const {
  Handle obj(open_object(object), H5Oclose);
  const htri_t found = H5Aexists(obj.get(), name.c_str());
  checked_status(found < 0 ? -1 : 0, "H5Aexists");
  return found > 0;
}

namespace {

/// Creates (replacing an existing one) attribute `name` of `type`/`space` on `obj` and
/// writes `value` (in memory type `mem_type`).
void put_attribute(hid_t obj, const std::string& name, hid_t type, hid_t space, hid_t mem_type,
                   const void* value, const std::string& path) {
  if (H5Aexists(obj, name.c_str()) > 0)
    check_status(H5Adelete(obj, name.c_str()), path, "H5Adelete");
  Handle attr(check_id(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), path,
                       "H5Acreate2"),
              H5Aclose);
  check_status(H5Awrite(attr.get(), mem_type, value), path, "H5Awrite");
}

} // namespace

void H5File::write_attribute(const std::string& object, const std::string& name,
                             const std::string& value) {
  Handle obj(open_object(object), H5Oclose);
  Handle type(checked(H5Tcopy(H5T_C_S1), "H5Tcopy"), H5Tclose);
  // Fixed length, null-padded; an empty string is stored as one NUL byte.
  checked_status(H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1)), "H5Tset_size");
  checked_status(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "H5Tset_strpad");
  Handle space(checked(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose);
  std::string buffer = value.empty() ? std::string(1, '\0') : value;
  put_attribute(obj.get(), name, type.get(), space.get(), type.get(), buffer.data(), path_);
}

void H5File::write_attribute(const std::string& object, const std::string& name, double value) {
  Handle obj(open_object(object), H5Oclose);
  Handle space(checked(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose);
  put_attribute(obj.get(), name, H5T_IEEE_F64LE, space.get(), H5T_NATIVE_DOUBLE, &value, path_);
}

void H5File::write_attribute(const std::string& object, const std::string& name,
                             std::int64_t value) {
  Handle obj(open_object(object), H5Oclose);
  Handle space(checked(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose);
  put_attribute(obj.get(), name, H5T_STD_I64LE, space.get(), H5T_NATIVE_INT64, &value, path_);
}

namespace {

/// Opens attribute `name` of `obj`; InputError naming file, object and attribute if absent.
Handle open_attribute(hid_t obj, const std::string& name, const std::string& where) {
  const htri_t found = H5Aexists(obj, name.c_str());
  if (found < 0)
    throw InputError(where + ": corrupt or unreadable HDF5 file (H5Aexists of \"" + name +
                     "\": " + detail::innermost_error() + ")");
  if (found == 0)
    throw InputError(where + ": no attribute \"" + name + "\"");
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attr.valid())
    throw InputError(where + ": corrupt or unreadable HDF5 file (H5Aopen of \"" + name +
                     "\": " + detail::innermost_error() + ")");
  return attr;
}

/// Throws InputError unless the attribute holds exactly one element.
void require_scalar(hid_t attr, const std::string& where, const std::string& name) {
  Handle space(H5Aget_space(attr), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1)
    throw InputError(where + ": attribute \"" + name + "\" is not a scalar");
}

/// Reads a scalar numeric attribute of class `cls` (or integer into double) as `mem_type`.
template <class T>
T read_numeric(hid_t obj, const std::string& name, const std::string& where, hid_t mem_type,
               bool allow_float) {
  Handle attr = open_attribute(obj, name, where);
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && !(allow_float && cls == H5T_FLOAT))
    throw InputError(where + ": attribute \"" + name + "\" is not " +
                     (allow_float ? "a number" : "an integer"));
  require_scalar(attr.get(), where, name);
  T value{};
  if (H5Aread(attr.get(), mem_type, &value) < 0)
    throw InputError(where + ": corrupt or unreadable HDF5 file (H5Aread of \"" + name +
                     "\": " + detail::innermost_error() + ")");
  return value;
}

} // namespace

std::string H5File::read_string_attribute(const std::string& object,
                                          const std::string& name) const {
  Handle obj(open_object(object), H5Oclose);
  const std::string at = where(absolute(object));
  Handle attr = open_attribute(obj.get(), name, at);
  Handle type(checked(H5Aget_type(attr.get()), "H5Aget_type"), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING)
    throw InputError(at + ": attribute \"" + name + "\" is not a string");
  require_scalar(attr.get(), at, name);
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(checked(H5Tcopy(H5T_C_S1), "H5Tcopy"), H5Tclose);
    checked_status(H5Tset_size(mem.get(), H5T_VARIABLE), "H5Tset_size");
    char* text = nullptr;
    checked_status(H5Aread(attr.get(), mem.get(), &text), "H5Aread");
    std::string value = text ? text : "";
    H5free_memory(text);
    return value;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::vector<char> buffer(size + 1, '\0');
  checked_status(H5Aread(attr.get(), type.get(), buffer.data()), "H5Aread");
  std::string value(buffer.data(), size);
  value.resize(value.find('\0') == std::string::npos ? size : value.find('\0'));
  return value;
}

double H5File::read_double_attribute(const std::string& object, const std::string& name) const {
  Handle obj(open_object(object), H5Oclose);
  return read_numeric<double>(obj.get(), name, where(absolute(object)), H5T_NATIVE_DOUBLE, true);
}

std::int64_t H5File::read_int_attribute(const std::string& object, const std::string& name) const {
  Handle obj(open_object(object), H5Oclose);
  return read_numeric<std::int64_t>(obj.get(), name, where(absolute(object)), H5T_NATIVE_INT64,
                                    false);
}

} // namespace wetpack::io
