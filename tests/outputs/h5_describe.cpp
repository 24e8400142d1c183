// Test helper: prints the shape and element kind of HDF5 datasets, one line each, so that the
// XDMF checks (check_xdmf.py) can compare what an .xmf declares with what the file holds
// without h5py. Reads "FILE<TAB>DATASET" lines on stdin (one process for many files: MPI
// start-up is the slow part) and prints "FILE<TAB>DATASET<TAB>ROWS COLS NDIMS Int|Float BYTES",
// "...<TAB>missing" for an absent dataset or "...<TAB>unreadable" for a file HDF5 cannot open.
#include <mpi.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>

#include "wetpack/io/hdf5_file.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  {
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
        if (file && !file->exists(dataset)) {
          result = "missing";
        } else if (file) {
          const auto s = file->shape(dataset);
          result = std::to_string(s.rows) + " " + std::to_string(s.cols) + " " +
                   std::to_string(s.ndims) + " " + (s.is_integer ? "Int " : "Float ") +
                   std::to_string(s.element_bytes);
        }
      } catch (const std::exception&) {
        result = "unreadable";
      }
      std::printf("%s\t%s\t%s\n", path.c_str(), dataset.c_str(), result.c_str());
    }
  }
  MPI_Finalize();
  return 0;
}
