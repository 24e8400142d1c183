// MPI tests of the XDMF companions (1, 2 and 3 ranks): a snapshot written in parallel is
// described from the HDF5 file itself, the .xmf written by rank 0 is well-formed XML that
// references every dataset with the global grain count, and a time series lists every
// snapshot with its time.
#include <catch2/catch.hpp>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/io/xdmf.hpp"

namespace fs = std::filesystem;
using namespace wetpack;
using namespace wetpack::io;

namespace {

int rank_of_world() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

std::string shared_dir() {
  std::string name;
  if (rank_of_world() == 0) {
    name = (fs::temp_directory_path() / ("wetpack_test_xdmf_" + std::to_string(getpid()))).string();
    fs::remove_all(name);
    fs::create_directories(name);
  }
  int len = static_cast<int>(name.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, MPI_COMM_WORLD);
  name.resize(static_cast<std::size_t>(len));
  MPI_Bcast(name.data(), len, MPI_CHAR, 0, MPI_COMM_WORLD);
  return name;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Minimal well-formedness check: tags nest and close, attribute quotes balance.
bool well_formed_xml(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t pos = 0;
  while ((pos = xml.find('<', pos)) != std::string::npos) {
    const std::size_t end = xml.find('>', pos);
    if (end == std::string::npos)
      return false;
    const std::string tag = xml.substr(pos + 1, end - pos - 1);
    pos = end + 1;
    if (tag.empty())
      return false;
    if (tag[0] == '?' || tag[0] == '!')
      continue; // declaration, DOCTYPE
    if (std::count(tag.begin(), tag.end(), '"') % 2 != 0)
      return false;
    const std::string name =
        tag.substr(tag[0] == '/', tag.find_first_of(" /", 1) - (tag[0] == '/'));
    if (tag[0] == '/') {
      if (open.empty() || open.back() != name)
        return false;
      open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(name);
    }
  }
  return open.empty();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1))
    ++n;
  return n;
}

/// Writes a snapshot where rank r holds r+1 grains; returns the global count.
std::int64_t write_snapshot(const std::string& path, double scale) {
  const int r = rank_of_world();
  const std::size_t n = static_cast<std::size_t>(r + 1);
  std::vector<Vec3> position(n, Vec3{scale, 2.0 * r, 3.0});
  std::vector<double> radius(n, 0.5e-3), stress(9 * n, -1.0e3), volume(n, 1.0e-9);
  std::vector<std::int64_t> id(n, r);
  H5File f = H5File::create_atomic(MPI_COMM_WORLD, path, true);
  f.write_vec3("/grains/position", position, "m");
  f.write_1d("/grains/radius", radius, "m");
  f.write_1d("/grains/id", id);
  f.write_2d("/grains/stress", stress, 9, "Pa");
  f.write_1d("/cells/volume", volume, "m^3");
  f.write_1d("/contacts/force", std::vector<double>(n + 1, 0.0), "N");
  f.commit();
  const std::int64_t local = static_cast<std::int64_t>(n);
  std::int64_t total = 0;
  MPI_Allreduce(&local, &total, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  return total;
}

} // namespace

TEST_CASE("io: XDMF snapshot references the datasets with the right shapes", "[io][mpi]") {
  const std::string dir = shared_dir();
  const std::string h5 = dir + "/snap_000.h5", xmf = dir + "/snap_000.xmf";
  const std::int64_t n = write_snapshot(h5, 1.0);
  const std::string N = std::to_string(n);
  XdmfSnapshot snap;
  {
    const H5File f = H5File::open_read(MPI_COMM_WORLD, h5);
    snap = describe_snapshot(f, h5_reference(xmf, h5), "/grains/position",
                             {"/grains/radius", "/grains/id", "/grains/stress", "/cells/volume"},
                             0.25);
    CHECK_THROWS_WITH(describe_snapshot(f, "snap_000.h5", "/grains/position", {"/contacts/force"}),
                      Catch::Contains(h5) && Catch::Contains("/contacts/force"));
    CHECK_THROWS_AS(describe_snapshot(f, "snap_000.h5", "/grains/radius", {}), InputError);
  }
  CHECK(snap.n_points == n);
  CHECK(snap.h5_reference == "snap_000.h5");
  write_xdmf_snapshot(MPI_COMM_WORLD, xmf, snap);
  CHECK_THROWS_WITH(write_xdmf_snapshot(MPI_COMM_WORLD, xmf, snap), Catch::Contains(xmf));
  CHECK_FALSE(fs::exists(xmf + ".tmp"));

  const std::string text = slurp(xmf);
  CHECK(well_formed_xml(text));
  CHECK(text.find("TopologyType=\"Polyvertex\" NumberOfElements=\"" + N + "\"") !=
        std::string::npos);
  CHECK(text.find("Dimensions=\"" + N +
                  " 3\" NumberType=\"Float\" Precision=\"8\">"
                  "snap_000.h5:/grains/position</DataItem>") != std::string::npos);
  CHECK(text.find("Dimensions=\"" + N +
                  "\" NumberType=\"Float\" Precision=\"8\">"
                  "snap_000.h5:/grains/radius</DataItem>") != std::string::npos);
  CHECK(text.find("Dimensions=\"" + N +
                  "\" NumberType=\"Int\" Precision=\"8\">"
                  "snap_000.h5:/grains/id</DataItem>") != std::string::npos);
  CHECK(text.find("Dimensions=\"" + N +
                  " 9\" NumberType=\"Float\" Precision=\"8\">"
                  "snap_000.h5:/grains/stress</DataItem>") != std::string::npos);
  CHECK(text.find("snap_000.h5:/cells/volume") != std::string::npos);
  CHECK(text.find("Name=\"stress\" AttributeType=\"Tensor\"") != std::string::npos);
  CHECK(text.find("Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\"") != std::string::npos);
  CHECK(text.find("<Time Value=\"0.25\"/>") != std::string::npos);
  CHECK(count(text, "<Attribute ") == 4);
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank_of_world() == 0)
    fs::remove_all(dir);
}

TEST_CASE("io: XDMF time series lists every snapshot as one temporal collection", "[io][mpi]") {
  const std::string dir = shared_dir();
  const std::string series_path = dir + "/run.xmf";
  XdmfSeries series(MPI_COMM_WORLD, series_path);
  std::int64_t n = 0;
  for (int k = 0; k < 3; ++k) {
    const std::string h5 = dir + "/snap_00" + std::to_string(k) + ".h5";
    n = write_snapshot(h5, 1.0 + k);
    const H5File f = H5File::open_read(MPI_COMM_WORLD, h5);
    series.add(describe_snapshot(f, h5_reference(series_path, h5), "/grains/position",
                                 {"/grains/radius"}, 0.1 * k));
    CHECK(count(slurp(series_path), "<Grid Name=\"grains\"") == static_cast<std::size_t>(k + 1));
  }
  const std::string text = slurp(series_path);
  CHECK(well_formed_xml(text));
  CHECK(count(text, "CollectionType=\"Temporal\"") == 1);
  CHECK(text.find("<Time Value=\"0\"/>") != std::string::npos);
  CHECK(text.find("<Time Value=\"0.10000000000000001\"/>") != std::string::npos);
  CHECK(text.find("<Time Value=\"0.20000000000000001\"/>") != std::string::npos);
  CHECK(count(text, "NumberOfElements=\"" + std::to_string(n) + "\"") == 3);
  for (int k = 0; k < 3; ++k)
    CHECK(text.find("snap_00" + std::to_string(k) + ".h5:/grains/position") != std::string::npos);
  CHECK_FALSE(fs::exists(series_path + ".tmp"));

  XdmfSeries again(MPI_COMM_WORLD, series_path); // same path, overwrite not asked
  CHECK_THROWS_WITH(again.add(series.snapshots().front()), Catch::Contains(series_path));
  CHECK(again.snapshots().empty());
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank_of_world() == 0)
    fs::remove_all(dir);
}
