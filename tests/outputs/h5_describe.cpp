// Test helper: prints the shape and element kind of HDF5 datasets, one line each, so that the
// XDMF checks (check_xdmf.py) can compare what an .xmf declares with what the file holds
// without h5py. Three modes:
//   wetpack_h5_describe                 reads "FILE<TAB>DATASET" lines on stdin (one process for
//       many files: MPI start-up is the slow part) and prints
//       "FILE<TAB>DATASET<TAB>ROWS COLS NDIMS Int|Float BYTES", "...<TAB>missing" for an absent
//       dataset or "...<TAB>unreadable" for a file HDF5 cannot open;
//   wetpack_h5_describe --list FILE...  every dataset of each file, one line each:
//       "FILE<TAB>DATASET<TAB>ROWS COLS NDIMS Int|Float BYTES<TAB>STORED_BYTES" and one line
//       "FILE<TAB>/<TAB>attributes<TAB>NAME=VALUE ..." with the root's string and number
//       attributes (the snapshot tests and benchmarks/snapshot_io.py read these);
//   wetpack_h5_describe --values FILE DATASET...  per dataset one line "DATASET<TAB>values"
//       (flattened, space-separated, %.17g for floating point).
// Exit status 0, or 1 when a --list/--values file or dataset cannot be read.
#include <hdf5.h>
#include <mpi.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "wetpack/io/hdf5_file.hpp"

namespace {

std::string shape_text(const wetpack::io::DatasetShape& s) {
  return std::to_string(s.rows) + " " + std::to_string(s.cols) + " " + std::to_string(s.ndims) +
         " " + (s.is_integer ? "Int " : "Float ") + std::to_string(s.element_bytes);
}

void describe_stdin() {
  std::string line, open_path;
  std::unique_ptr<wetpack::io::H5File> file;
  while (std::getline(std::cin, line)) {
    const std::size_t tab = line.find('\t');
    if (tab == std::string::npos)
      continue;
    const std::string path = line.substr(0, tab), dataset = line.substr(tab + 1);
    std::string result = "unreadable";
    try {
      if (path != open_path) {
        file.reset();
        open_path = path;
        file = std::make_unique<wetpack::io::H5File>(
            wetpack::io::H5File::open_read(MPI_COMM_SELF, path));
      }
      if (file && !file->exists(dataset))
        result = "missing";
      else if (file)
        result = shape_text(file->shape(dataset));
    } catch (const std::exception&) {
      result = "unreadable";
    }
    std::printf("%s\t%s\t%s\n", path.c_str(), dataset.c_str(), result.c_str());
  }
}

/// H5Ovisit callback: collects the names of datasets.
herr_t collect(hid_t, const char* name, const H5O_info_t* info, void* out) {
  if (info->type == H5O_TYPE_DATASET)
    static_cast<std::vector<std::string>*>(out)->push_back(std::string("/") + name);
  return 0;
}

/// H5Aiterate callback: appends " name=value" for string, integer and float attributes.
herr_t attribute_text(hid_t loc, const char* name, const H5A_info_t*, void* out) {
  std::string& text = *static_cast<std::string*>(out);
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  std::string value;
  if (H5Tget_class(t) == H5T_STRING) {
    if (H5Tis_variable_str(t) > 0) {
      char* s = nullptr;
      const hid_t mem = H5Tcopy(H5T_C_S1);
      H5Tset_size(mem, H5T_VARIABLE);
      if (H5Aread(a, mem, &s) >= 0 && s) {
        value = s;
        H5free_memory(s);
      }
      H5Tclose(mem);
    } else {
      std::vector<char> buf(H5Tget_size(t) + 1, '\0');
      H5Aread(a, t, buf.data());
      value = buf.data();
    }
  } else if (H5Tget_class(t) == H5T_INTEGER) {
    long long v = 0;
    H5Aread(a, H5T_NATIVE_LLONG, &v);
    value = std::to_string(v);
  } else if (H5Tget_class(t) == H5T_FLOAT) {
    double v = 0;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    value = buf;
  }
  H5Tclose(t);
  H5Aclose(a);
  for (char& c : value)
    if (c == ' ' || c == '\t' || c == '\n')
      c = '_';
  text += std::string(" ") + name + "=" + value;
  return 0;
}

int list(int argc, char** argv) {
  for (int k = 2; k < argc; ++k) {
    const std::string path = argv[k];
    try {
      const auto f = wetpack::io::H5File::open_read(MPI_COMM_SELF, path);
      const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
      if (id < 0)
        return 1;
      std::vector<std::string> names;
      H5Ovisit(id, H5_INDEX_NAME, H5_ITER_INC, collect, &names);
      for (const std::string& d : names) {
        const hid_t ds = H5Dopen2(id, d.c_str(), H5P_DEFAULT);
        const long long stored = static_cast<long long>(H5Dget_storage_size(ds));
        H5Dclose(ds);
        std::printf("%s\t%s\t%s\t%lld\n", path.c_str(), d.c_str(), shape_text(f.shape(d)).c_str(),
                    stored);
      }
      std::string attrs;
      hsize_t at = 0;
      H5Aiterate2(id, H5_INDEX_NAME, H5_ITER_INC, &at, attribute_text, &attrs);
      std::printf("%s\t/\tattributes\t%s\n", path.c_str(), attrs.c_str());
      H5Fclose(id);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "wetpack_h5_describe: %s\n", e.what());
      return 1;
    }
  }
  return 0;
}

int values(int argc, char** argv) {
  const std::string path = argv[2];
  try {
    const auto f = wetpack::io::H5File::open_read(MPI_COMM_SELF, path);
    for (int k = 3; k < argc; ++k) {
      const std::string dataset = argv[k];
      std::printf("%s\t", dataset.c_str());
      const char* sep = "";
      if (f.shape(dataset).is_integer)
        for (const auto v : f.read_all<std::int64_t>(dataset)) {
          std::printf("%s%lld", sep, static_cast<long long>(v));
          sep = " ";
        }
      else
        for (const double v : f.read_all<double>(dataset)) {
          std::printf("%s%.17g", sep, v);
          sep = " ";
        }
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wetpack_h5_describe: %s\n", e.what());
    return 1;
  }
  return 0;
}

} // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int status = 0;
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "--list")
    status = list(argc, argv);
  else if (mode == "--values" && argc >= 4)
    status = values(argc, argv);
  else if (mode.empty())
    describe_stdin();
  else {
    std::fprintf(stderr,
                 "usage: wetpack_h5_describe [--list FILE... | --values FILE DATASET...]\n");
    status = 2;
  }
  MPI_Finalize();
  return status;
}
