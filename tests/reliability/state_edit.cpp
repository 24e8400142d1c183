// Test helper: edits one value of a wetpack HDF5 file in place, so the bad-input table can
// make damaged state snapshots (NaN water, out-of-range angles, ...) without h5py.
//   wetpack_state_edit FILE attr NAME VALUE          root attribute (its integer/float type kept)
//   wetpack_state_edit FILE data DATASET INDEX VALUE element INDEX of the flattened dataset
// VALUE is parsed with strtod/strtoll ("nan", "inf", "-1e3", "2"). Exit status 0 or 1.
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

int fail(const std::string& what) {
  std::fprintf(stderr, "wetpack_state_edit: %s\n", what.c_str());
  return 1;
}

bool write_value(hid_t obj, hid_t type, const char* text, bool attribute, hid_t space) {
  const bool integer = H5Tget_class(type) == H5T_INTEGER;
  const double d = std::strtod(text, nullptr);
  const long long i = std::strtoll(text, nullptr, 10);
  const void* buf = integer ? static_cast<const void*>(&i) : static_cast<const void*>(&d);
  const hid_t mem = integer ? H5T_NATIVE_LLONG : H5T_NATIVE_DOUBLE;
  if (attribute)
    return H5Awrite(obj, mem, buf) >= 0;
  const hsize_t one = 1;
  const hid_t mspace = H5Screate_simple(1, &one, nullptr);
  const bool ok = H5Dwrite(obj, mem, mspace, space, H5P_DEFAULT, buf) >= 0;
  H5Sclose(mspace);
  return ok;
}

} // namespace

int main(int argc, char** argv) {
  if (argc < 5)
    return fail("usage: FILE attr NAME VALUE | FILE data DATASET INDEX VALUE");
  const std::string kind = argv[2];
  const hid_t file = H5Fopen(argv[1], H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0)
    return fail(std::string("cannot open ") + argv[1]);
  bool ok = false;
  if (kind == "attr") {
    const hid_t a = H5Aopen(file, argv[3], H5P_DEFAULT);
    if (a >= 0) {
      const hid_t t = H5Aget_type(a);
      ok = write_value(a, t, argv[4], true, -1);
      H5Tclose(t);
      H5Aclose(a);
    }
  } else if (kind == "data" && argc >= 6) {
    const hid_t d = H5Dopen2(file, argv[3], H5P_DEFAULT);
    if (d >= 0) {
      const hid_t t = H5Dget_type(d), s = H5Dget_space(d);
      const int nd = H5Sget_simple_extent_ndims(s);
      hsize_t dims[2] = {1, 1}, at[2] = {0, 0};
      H5Sget_simple_extent_dims(s, dims, nullptr);
      const hsize_t index = std::strtoull(argv[4], nullptr, 10), cols = nd == 2 ? dims[1] : 1;
      at[0] = index / cols;
      at[1] = index % cols;
      const hsize_t count[2] = {1, 1};
      H5Sselect_hyperslab(s, H5S_SELECT_SET, at, nullptr, count, nullptr);
      ok = at[0] < dims[0] && write_value(d, t, argv[5], false, s);
      H5Sclose(s);
      H5Tclose(t);
      H5Dclose(d);
    }
  }
  H5Fclose(file);
  return ok ? 0 : fail(std::string("cannot edit ") + argv[3] + " in " + argv[1]);
}
