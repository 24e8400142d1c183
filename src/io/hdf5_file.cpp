// Parallel HDF5 file: open/create/close and distributed dataset transfer. Rank r's rows go to
// global rows [offset_r, offset_r + n_r), offset_r = MPI_Exscan(n), total = MPI_Allreduce(n),
// written and read with H5FD_MPIO_COLLECTIVE; empty ranks select nothing but still take part.
#include "wetpack/io/hdf5_file.hpp"

#include <algorithm>
#include <cerrno>
#include <filesystem>

#include "hdf5_detail.hpp"
#include "root_check.hpp"
#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"

namespace wetpack::io {

using detail::check_id;
using detail::check_status;
using detail::Handle;

namespace {

/// HDF5 file (storage) type of an element type: little-endian IEEE / two's complement.
template <class T> hid_t file_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_IEEE_F64LE;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_STD_I64LE;
  else
    return H5T_STD_I32LE;
}

/// File-access property list for the MPI-IO driver on `comm`; file format of HDF5 1.8 and
/// later (dense attribute storage, so long attributes such as the options list fit).
Handle mpio_fapl(MPI_Comm comm, const std::string& path) {
  Handle fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), path, "H5Pcreate"), H5Pclose);
  check_status(H5Pset_fapl_mpio(fapl.get(), comm, MPI_INFO_NULL), path, "H5Pset_fapl_mpio");
  check_status(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), path,
               "H5Pset_libver_bounds");
  return fapl;
}

/// Transfer property list requesting collective MPI-IO.
Handle collective_dxpl(const std::string& path) {
  Handle dxpl(check_id(H5Pcreate(H5P_DATASET_XFER), path, "H5Pcreate"), H5Pclose);
  check_status(H5Pset_dxpl_mpio(dxpl.get(), H5FD_MPIO_COLLECTIVE), path, "H5Pset_dxpl_mpio");
  return dxpl;
}

/// Selects rows [first, first + rows) x all `cols` of `space` (or nothing if rows == 0); for
/// a 1-D space only the first entry of start/count is used (cols is then 1).
void select_rows(hid_t space, std::int64_t first, std::int64_t rows, std::int64_t cols,
                 const std::string& path) {
  if (rows == 0) {
    check_status(H5Sselect_none(space), path, "H5Sselect_none");
    return;
  }
  hsize_t start[2] = {static_cast<hsize_t>(first), 0};
  hsize_t count[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  check_status(H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr), path,
               "H5Sselect_hyperslab");
}

/// 1-D memory space of `n` elements (one element, unselected, when n == 0).
Handle memory_space(std::size_t n, const std::string& path) {
  hsize_t dims[1] = {static_cast<hsize_t>(std::max<std::size_t>(n, 1))};
  Handle space(check_id(H5Screate_simple(1, dims, nullptr), path, "H5Screate_simple"), H5Sclose);
  if (n == 0)
    check_status(H5Sselect_none(space.get()), path, "H5Sselect_none");
  return space;
}

/// Absolute form of an object path ("grains/x" -> "/grains/x").
std::string absolute(const std::string& p) {
  return (!p.empty() && p[0] == '/') ? p : "/" + p;
}

} // namespace

std::pair<std::int64_t, std::int64_t> block_rows(std::int64_t total, int rank, int size) {
  const std::int64_t base = total / size, extra = total % size;
  const std::int64_t begin = rank * base + std::min<std::int64_t>(rank, extra);
  return {begin, begin + base + (rank < extra ? 1 : 0)};
}

// ---- life cycle ---------------------------------------------------------------------------

H5File H5File::create(MPI_Comm comm, const std::string& path, bool overwrite) {
  detail::silence_errors();
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int status = 0;
  std::string message;
  if (rank == 0) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path parent = fs::path(path).parent_path();
    if (!overwrite && fs::exists(path, ec)) {
      status = 1;
      message = path + ": file exists; refusing to overwrite it (ask for overwrite)";
    } else if (!parent.empty() && !fs::is_directory(parent, ec)) {
      status = 1;
      message = path + ": cannot create file: directory " + parent.string() + " does not exist";
    }
  }
  detail::throw_if_root_failed<InputError>(comm, status, message);
  Handle fapl = mpio_fapl(comm, path);
  errno = 0;
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  const int saved = errno;
  const std::string failure = collective_failure(
      comm, id >= 0,
      id >= 0 ? "" : path + ": cannot create HDF5 file: " + detail::failure_reason(path, saved));
  if (!failure.empty()) {
    if (id >= 0)
      H5Fclose(id);
    // A full disk is the machine's state; anything else (permissions, a directory) the user's.
    if (saved == ENOSPC || saved == EDQUOT)
      throw OutputError(failure);
    throw InputError(failure);
  }
  return H5File(comm, path, id);
}

H5File H5File::create_atomic(MPI_Comm comm, const std::string& path, bool overwrite) {
  auto atomic = std::make_unique<AtomicPath>(comm, path, overwrite);
  H5File file = create(comm, atomic->tmp_path(), true);
  file.path_ = path;
  file.atomic_ = std::move(atomic);
  return file;
}

H5File H5File::open_read(MPI_Comm comm, const std::string& path) {
  detail::silence_errors();
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int status = 0;
  std::string message;
  if (rank == 0) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      status = 1;
      message = path + ": no such file";
    } else {
      detail::QuietErrors quiet;
      if (H5Fis_hdf5(path.c_str()) <= 0) {
        status = 1;
        message = path + ": not an HDF5 file";
      }
    }
  }
  detail::throw_if_root_failed<InputError>(comm, status, message);
  Handle fapl = mpio_fapl(comm, path);
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get());
  // HDF5's innermost message says what is wrong ("truncated file: eof = ...").
  const std::string failure = collective_failure(
      comm, id >= 0,
      id >= 0 ? ""
              : path + ": cannot open HDF5 file for reading (corrupt or truncated?): " +
                    detail::innermost_error());
  if (!failure.empty()) {
    if (id >= 0)
      H5Fclose(id);
    throw InputError(failure);
  }
  return H5File(comm, path, id, true);
}

H5File::H5File(H5File&& o) noexcept
    : comm_(o.comm_), path_(std::move(o.path_)), id_(o.id_), atomic_(std::move(o.atomic_)),
      read_only_(o.read_only_) {
  o.id_ = -1;
}

H5File& H5File::operator=(H5File&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0)
      H5Fclose(id_);
    comm_ = o.comm_;
    path_ = std::move(o.path_);
    id_ = o.id_;
    atomic_ = std::move(o.atomic_);
    read_only_ = o.read_only_;
    o.id_ = -1;
  }
  return *this;
}

H5File::~H5File() {
  if (id_ >= 0)
    H5Fclose(id_); // errors cannot be reported from a destructor
}

void H5File::close() {
  if (id_ < 0)
    return;
  errno = 0;
  const herr_t status = H5Fclose(id_);
  const int saved = errno;
  id_ = -1;
  // Closing flushes the metadata: a full disk often shows here first, maybe on some ranks only.
  std::string problem;
  if (status < 0)
    problem = read_only_ ? path_ + ": corrupt or unreadable HDF5 file (H5Fclose: " +
                               detail::innermost_error() + ")"
                         : detail::failure_message(path_, "H5Fclose", saved);
  const std::string failure = collective_failure(comm_, status >= 0, problem);
  if (!failure.empty()) {
    if (read_only_)
      throw InputError(failure);
    throw OutputError(failure);
  }
}

void H5File::commit() {
  close();
  if (atomic_)
    atomic_->commit();
}

std::int64_t H5File::checked(std::int64_t id, const char* what) const {
  const int saved = errno;
  if (id >= 0)
    return id;
  if (read_only_)
    throw InputError(path_ + ": corrupt or unreadable HDF5 file (" + what + ": " +
                     detail::innermost_error() + ")");
  throw OutputError(detail::failure_message(path_, what, saved));
}

void H5File::checked_status(int status, const char* what) const {
  checked(status < 0 ? -1 : 0, what);
}

std::string H5File::where(const std::string& object) const {
  return path_ + ": " + object;
}

bool H5File::exists(const std::string& path) const {
  if (id_ < 0)
    throw RunError(path_ + ": file is closed");
  const std::string p = absolute(path);
  if (p == "/")
    return true;
  // Walk the components so a missing intermediate group is "false", not an HDF5 error.
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = p.find('/', pos + 1);
    const std::string prefix = p.substr(0, pos);
    const htri_t found = H5Lexists(id_, prefix.c_str(), H5P_DEFAULT);
    checked_status(found < 0 ? -1 : 0, "H5Lexists");
    if (found == 0)
      return false;
    if (pos != std::string::npos) {
      Handle obj(H5Oopen(id_, prefix.c_str(), H5P_DEFAULT), H5Oclose);
      if (!obj.valid() || H5Iget_type(obj.get()) != H5I_GROUP)
        return false;
    }
  }
  return true;
}

// ---- writes -------------------------------------------------------------------------------

template <H5Value T>
void H5File::write_rows(const std::string& dataset, const T* data, std::size_t count,
                        std::size_t cols, int ndims, const std::string& unit) {
  const std::string name = absolute(dataset);
  long long shape_local[2] = {static_cast<long long>(cols),
                              (cols == 0 || count % cols != 0) ? 1LL : 0LL};
  long long shape_max[2] = {0, 0}, cols_min = 0;
  MPI_Allreduce(shape_local, shape_max, 2, MPI_LONG_LONG, MPI_MAX, comm_);
  MPI_Allreduce(&shape_local[0], &cols_min, 1, MPI_LONG_LONG, MPI_MIN, comm_);
  if (shape_max[1] != 0 || cols_min != shape_max[0])
    throw RunError(where(name) + ": local size is not a multiple of the row width, or the "
                                 "row width differs between ranks");
  if (exists(name))
    throw RunError(where(name) + ": dataset exists already");

  const std::int64_t rows = static_cast<std::int64_t>(count / cols);
  std::int64_t offset = 0, total = 0;
  MPI_Exscan(&rows, &offset, 1, MPI_INT64_T, MPI_SUM, comm_);
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  if (rank == 0)
    offset = 0; // MPI_Exscan leaves rank 0's result undefined
  MPI_Allreduce(&rows, &total, 1, MPI_INT64_T, MPI_SUM, comm_);

  hsize_t dims[2] = {static_cast<hsize_t>(total), static_cast<hsize_t>(cols)};
  Handle fspace(checked(H5Screate_simple(ndims, dims, nullptr), "H5Screate_simple"), H5Sclose);
  Handle lcpl(checked(H5Pcreate(H5P_LINK_CREATE), "H5Pcreate"), H5Pclose);
  checked_status(H5Pset_create_intermediate_group(lcpl.get(), 1),
                 "H5Pset_create_intermediate_group");
  Handle dset(checked(H5Dcreate2(id_, name.c_str(), file_type<T>(), fspace.get(), lcpl.get(),
                                 H5P_DEFAULT, H5P_DEFAULT),
                      "H5Dcreate2"),
              H5Dclose);
  // A failed write is agreed on by every rank (MPI-IO may fail on some ranks only), so all
  // ranks throw the same RunError and none is left in a later collective call.
  herr_t status = 0;
  int saved = 0;
  if (detail::test_enospc_due()) {
    status = -1;
    saved = ENOSPC;
  } else if (total > 0) {
    select_rows(fspace.get(), offset, rows, static_cast<std::int64_t>(cols), path_);
    Handle mspace = memory_space(count, path_);
    Handle dxpl = collective_dxpl(path_);
    const T dummy{};
    errno = 0;
    status = H5Dwrite(dset.get(), detail::native_type<T>(), mspace.get(), fspace.get(), dxpl.get(),
                      count > 0 ? data : &dummy);
    saved = errno;
  }
  const std::string failure = collective_failure(
      comm_, status >= 0, status < 0 ? detail::failure_message(path_, "H5Dwrite", saved) : "");
  if (!failure.empty())
    throw OutputError(failure);
  dset.reset();
  if (!unit.empty())
    write_attribute(name, "unit", unit);
}

void H5File::write_1d(const std::string& d, std::span<const double> v, const std::string& u) {
  write_rows(d, v.data(), v.size(), 1, 1, u);
}
void H5File::write_1d(const std::string& d, std::span<const std::int64_t> v, const std::string& u) {
  write_rows(d, v.data(), v.size(), 1, 1, u);
}
void H5File::write_1d(const std::string& d, std::span<const std::int32_t> v, const std::string& u) {
  write_rows(d, v.data(), v.size(), 1, 1, u);
}
void H5File::write_2d(const std::string& d, std::span<const double> v, std::size_t cols,
                      const std::string& u) {
  write_rows(d, v.data(), v.size(), cols, 2, u);
}
void H5File::write_2d(const std::string& d, std::span<const std::int64_t> v, std::size_t cols,
                      const std::string& u) {
  write_rows(d, v.data(), v.size(), cols, 2, u);
}
void H5File::write_2d(const std::string& d, std::span<const std::int32_t> v, std::size_t cols,
                      const std::string& u) {
  write_rows(d, v.data(), v.size(), cols, 2, u);
}

void H5File::write_vec3(const std::string& d, std::span<const Vec3> v, const std::string& u) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const Vec3& p : v)
    flat.insert(flat.end(), {p.x, p.y, p.z});
  write_rows(d, flat.data(), flat.size(), 3, 2, u);
}

// ---- reads --------------------------------------------------------------------------------

DatasetShape H5File::shape(const std::string& dataset) const {
  const std::string name = absolute(dataset);
  if (!exists(name))
    throw InputError(where(name) + ": no such dataset");
  Handle dset(H5Oopen(id_, name.c_str(), H5P_DEFAULT), H5Oclose);
  if (!dset.valid() || H5Iget_type(dset.get()) != H5I_DATASET)
    throw InputError(where(name) + ": not a dataset");
  Handle space(checked(H5Dget_space(dset.get()), "H5Dget_space"), H5Sclose);
  const int ndims = H5Sget_simple_extent_ndims(space.get());
  if (ndims != 1 && ndims != 2)
    throw InputError(where(name) + ": dataset has " + std::to_string(ndims) +
                     " dimensions, expected 1 or 2");
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  Handle type(checked(H5Dget_type(dset.get()), "H5Dget_type"), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT)
    throw InputError(where(name) + ": dataset is not numeric");
  return {static_cast<std::int64_t>(dims[0]), static_cast<std::int64_t>(dims[1]), ndims,
          cls == H5T_INTEGER, static_cast<int>(H5Tget_size(type.get()))};
}

template <H5Value T>
std::vector<T> H5File::read_rows(const std::string& dataset, std::int64_t begin,
                                 std::int64_t end) const {
  const std::string name = absolute(dataset);
  const DatasetShape s = shape(name);
  if (std::is_integral_v<T> && !s.is_integer)
    throw InputError(where(name) + ": dataset holds floating-point values, expected integers");
  Handle dset(checked(H5Dopen2(id_, name.c_str(), H5P_DEFAULT), "H5Dopen2"), H5Dclose);
  const bool bad_range = begin < 0 || end < begin || end > s.rows;
  if (!detail::all_ranks_ok(comm_, !bad_range))
    throw RunError(where(name) + ": row range outside the dataset of " + std::to_string(s.rows) +
                   " rows (this rank: [" + std::to_string(begin) + ", " + std::to_string(end) +
                   "))");
  const std::int64_t rows = end - begin;
  std::vector<T> out(static_cast<std::size_t>(rows * s.cols));
  std::int64_t max_rows = 0;
  MPI_Allreduce(&rows, &max_rows, 1, MPI_INT64_T, MPI_MAX, comm_);
  if (max_rows == 0)
    return out;
  Handle fspace(checked(H5Dget_space(dset.get()), "H5Dget_space"), H5Sclose);
  select_rows(fspace.get(), begin, rows, s.cols, path_);
  Handle mspace = memory_space(out.size(), path_);
  Handle dxpl = collective_dxpl(path_);
  T dummy{};
  checked_status(H5Dread(dset.get(), detail::native_type<T>(), mspace.get(), fspace.get(),
                         dxpl.get(), out.empty() ? &dummy : out.data()),
                 "H5Dread");
  return out;
}

template <H5Value T> std::vector<T> H5File::read_all(const std::string& dataset) const {
  return read_rows<T>(dataset, 0, row_count(dataset));
}

std::vector<Vec3> H5File::read_vec3_rows(const std::string& dataset, std::int64_t begin,
                                         std::int64_t end) const {
  const DatasetShape s = shape(dataset);
  if (s.ndims != 2 || s.cols != 3)
    throw InputError(where(absolute(dataset)) + ": expected an n x 3 dataset");
  const std::vector<double> flat = read_rows<double>(dataset, begin, end);
  std::vector<Vec3> out(flat.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
  return out;
}

template std::vector<double> H5File::read_rows<double>(const std::string&, std::int64_t,
                                                       std::int64_t) const;
template std::vector<std::int64_t> H5File::read_rows<std::int64_t>(const std::string&, std::int64_t,
                                                                   std::int64_t) const;
template std::vector<std::int32_t> H5File::read_rows<std::int32_t>(const std::string&, std::int64_t,
                                                                   std::int64_t) const;
template std::vector<double> H5File::read_all<double>(const std::string&) const;
template std::vector<std::int64_t> H5File::read_all<std::int64_t>(const std::string&) const;
template std::vector<std::int32_t> H5File::read_all<std::int32_t>(const std::string&) const;

} // namespace wetpack::io
