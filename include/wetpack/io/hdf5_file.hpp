// Parallel HDF5 file (MPI-IO driver, collective transfers) holding wetpack's distributed
// per-grain arrays. A distributed dataset is a row-major table of n_global x k values; rank r
// contributes rows [offset_r, offset_r + n_r) where offset_r = sum_{q<r} n_q (MPI_Exscan) and
// n_global = sum_q n_q (MPI_Allreduce). Ranks with zero rows take part with an empty selection.
//
// Every member function except path() and comm() is collective on the file's communicator:
// all ranks call it in the same order with the same dataset/attribute names (and, for
// attributes, the same values), as parallel HDF5 requires for metadata operations.
#pragma once
#include <mpi.h>

#include <concepts>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "wetpack/core/vec3.hpp"
#include "wetpack/io/atomic_path.hpp"

namespace wetpack::io {

/// Element types a dataset may hold: IEEE double, 64-bit and 32-bit signed integers.
template <class T>
concept H5Value =
    std::same_as<T, double> || std::same_as<T, std::int64_t> || std::same_as<T, std::int32_t>;

/// Global shape and element kind of a dataset: `rows` (first dimension) and `cols` (second
/// dimension; 1 for a 1-D dataset), `ndims` is 1 or 2; `is_integer` false for floating point;
/// `element_bytes` the stored size of one value (8 for double/int64, 4 for int32).
struct DatasetShape {
  std::int64_t rows = 0;
  std::int64_t cols = 1;
  int ndims = 1;
  bool is_integer = false;
  int element_bytes = 8;
};

/// Even block split of `total` rows over `size` ranks: rank `rank` gets [first, second);
/// the first `total % size` ranks hold one row more. Pure function, for restart load balance.
std::pair<std::int64_t, std::int64_t> block_rows(std::int64_t total, int rank, int size);

/// Calls fn(begin, end) over this rank's share (block_rows) of `n` rows in chunks of 2^16;
/// every rank makes the same number of calls (empty ranges at the end), as the collective
/// reads need.
template <class Fn> void for_my_rows(MPI_Comm comm, std::int64_t n, Fn fn) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const auto [lo, hi] = block_rows(n, rank, size);
  const std::int64_t chunk = 1 << 16, longest = n / size + 1;
  for (std::int64_t c = 0; c * chunk < longest; ++c) {
    const std::int64_t b = std::min(hi, lo + c * chunk), e = std::min(hi, b + chunk);
    fn(b, e);
  }
}

/// RAII handle of an open parallel HDF5 file; move-only. Closing (destructor or close()) is
/// collective. Errors: InputError for the user's files (missing, not HDF5, missing dataset or
/// attribute, wrong element class, a corrupt or truncated file), OutputError (a RunError) for
/// failures while writing (a full disk: "No space left on device"); every message is one line
/// starting with the file's path. HDF5's own error-stack printing is turned off by the first
/// create/open.
class H5File {
public:
  /// Creates `path` for writing on all ranks of `comm` (not owned; must outlive the file).
  /// Throws InputError naming the path if it exists and `overwrite` is false, or if it cannot
  /// be created (e.g. missing directory).
  static H5File create(MPI_Comm comm, const std::string& path, bool overwrite = false);

  /// Creates "path.tmp" (replacing a stale one) and renames it to `path` in commit(); a file
  /// never committed is removed when destroyed, so `path` is never left half-written.
  /// Throws InputError naming `path` if it exists and `overwrite` is false.
  static H5File create_atomic(MPI_Comm comm, const std::string& path, bool overwrite = false);

  /// Opens an existing file read-only. Throws InputError naming the path if it does not
  /// exist or is not an HDF5 file.
  static H5File open_read(MPI_Comm comm, const std::string& path);

  H5File(H5File&& other) noexcept;
  H5File& operator=(H5File&& other) noexcept;
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  ~H5File();

  /// Flushes and closes the file (idempotent). An atomic file is not committed by this.
  void close();
  /// Closes the file and, for create_atomic files, renames "path.tmp" to the final path.
  void commit();

  /// Final path of the file (for create_atomic, the name it gets at commit()).
  const std::string& path() const { return path_; }
  /// The communicator the file was opened on (not owned).
  MPI_Comm comm() const { return comm_; }

  // ---- distributed writes: `local` holds this rank's rows in global order -------------
  // `dataset` is an absolute path such as "/grains/position"; missing groups are created.
  // The dataset must not exist yet (RunError). A non-empty `unit` is stored as the
  // dataset's string attribute "unit" (e.g. "m", "Pa").

  /// 1-D dataset of sum_r local.size() values.
  void write_1d(const std::string& dataset, std::span<const double> local,
                const std::string& unit = {});
  void write_1d(const std::string& dataset, std::span<const std::int64_t> local,
                const std::string& unit = {});
  void write_1d(const std::string& dataset, std::span<const std::int32_t> local,
                const std::string& unit = {});

  /// 2-D dataset n x `cols`, row-major; local.size() must be a multiple of `cols`, which
  /// must be the same on every rank (RunError otherwise).
  void write_2d(const std::string& dataset, std::span<const double> local, std::size_t cols,
                const std::string& unit = {});
  void write_2d(const std::string& dataset, std::span<const std::int64_t> local, std::size_t cols,
                const std::string& unit = {});
  void write_2d(const std::string& dataset, std::span<const std::int32_t> local, std::size_t cols,
                const std::string& unit = {});

  /// n x 3 double dataset from 3-vectors (positions, velocities, forces).
  void write_vec3(const std::string& dataset, std::span<const Vec3> local,
                  const std::string& unit = {});

  // ---- reads ------------------------------------------------------------------------

  /// True if `path` names an existing group or dataset ("/" always exists).
  bool exists(const std::string& path) const;
  /// Global shape of `dataset`; InputError naming the file if it is missing or not 1-D/2-D.
  DatasetShape shape(const std::string& dataset) const;
  /// Global row count of `dataset`.
  std::int64_t row_count(const std::string& dataset) const { return shape(dataset).rows; }

  /// This rank's rows [begin, end) of `dataset` (each rank its own range, possibly empty),
  /// (end - begin) * cols values, row-major. Values are converted to T by HDF5; reading
  /// floating-point data as an integer type is an InputError. Range outside the dataset:
  /// RunError.
  template <H5Value T>
  std::vector<T> read_rows(const std::string& dataset, std::int64_t begin, std::int64_t end) const;
  /// The whole of `dataset` on every rank (for small tables).
  template <H5Value T> std::vector<T> read_all(const std::string& dataset) const;
  /// Rows [begin, end) of an n x 3 dataset as 3-vectors.
  std::vector<Vec3> read_vec3_rows(const std::string& dataset, std::int64_t begin,
                                   std::int64_t end) const;

  // ---- attributes on "/" (file root), a group or a dataset ---------------------------
  // Writing replaces an attribute of the same name. Reading a missing attribute or one of
  // another kind is an InputError naming the file, object and attribute.

  bool has_attribute(const std::string& object, const std::string& name) const;
  void write_attribute(const std::string& object, const std::string& name,
                       const std::string& value);
  void write_attribute(const std::string& object, const std::string& name, const char* value) {
    write_attribute(object, name, std::string(value));
  }
  void write_attribute(const std::string& object, const std::string& name, double value);
  void write_attribute(const std::string& object, const std::string& name, std::int64_t value);
  void write_attribute(const std::string& object, const std::string& name, int value) {
    write_attribute(object, name, static_cast<std::int64_t>(value));
  }
  /// Reads a fixed- or variable-length string attribute.
  std::string read_string_attribute(const std::string& object, const std::string& name) const;
  double read_double_attribute(const std::string& object, const std::string& name) const;
  /// Reads an integer attribute (any integer width) as int64.
  std::int64_t read_int_attribute(const std::string& object, const std::string& name) const;

private:
  H5File(MPI_Comm comm, std::string path, std::int64_t id, bool read_only = false)
      : comm_(comm), path_(std::move(path)), id_(id), read_only_(read_only) {}

  /// Returns `id`, or throws when it is negative: InputError("corrupt or unreadable") on a
  /// file opened for reading (the file is at fault), RunError on one being written; both name
  /// the file, the HDF5 call and the reason (errno's text or HDF5's innermost message).
  std::int64_t checked(std::int64_t id, const char* what) const;
  /// checked() for an HDF5 status code (negative on failure).
  void checked_status(int status, const char* what) const;

  template <H5Value T>
  void write_rows(const std::string& dataset, const T* data, std::size_t count, std::size_t cols,
                  int ndims, const std::string& unit);
  std::int64_t open_object(const std::string& object) const;
  std::string where(const std::string& object) const;

  MPI_Comm comm_ = MPI_COMM_NULL; // not owned
  std::string path_;
  std::int64_t id_ = -1;               // hid_t of the open file, -1 when closed
  std::unique_ptr<AtomicPath> atomic_; // set for create_atomic files
  bool read_only_ = false;             // opened by open_read
};

} // namespace wetpack::io
