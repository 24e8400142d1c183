// MPI tests of the parallel HDF5 layer (run at 1, 2 and 3 ranks): distributed 1-D and 2-D
// datasets round-trip bit-exactly through any row distribution, ranks with zero rows take
// part, attributes and provenance round-trip, schema checks and bad files give InputError
// naming the file, and atomic output never leaves a .tmp nor overwrites unasked.
#include <catch2/catch.hpp>
#include <mpi.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "wetpack/core/error.hpp"
#include "wetpack/io/hdf5_file.hpp"
#include "wetpack/io/provenance.hpp"

namespace fs = std::filesystem;
using namespace wetpack;
using namespace wetpack::io;

namespace {

int comm_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int comm_size() {
  int s = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

/// A directory shared by all ranks (named by rank 0), removed at the end of the test.
struct SharedTempDir {
  fs::path dir;
  SharedTempDir() {
    std::string name;
    if (comm_rank() == 0) {
      name = (fs::temp_directory_path() /
              ("wetpack_test_io_" + std::to_string(getpid()) + "_" + std::to_string(comm_size())))
                 .string();
      fs::remove_all(name);
      fs::create_directories(name);
    }
    int len = static_cast<int>(name.size());
    MPI_Bcast(&len, 1, MPI_INT, 0, MPI_COMM_WORLD);
    name.resize(static_cast<std::size_t>(len));
    MPI_Bcast(name.data(), len, MPI_CHAR, 0, MPI_COMM_WORLD);
    dir = name;
  }
  ~SharedTempDir() {
    MPI_Barrier(MPI_COMM_WORLD);
    if (comm_rank() == 0)
      fs::remove_all(dir);
  }
  std::string file(const std::string& name) const { return (dir / name).string(); }
};

/// Known, non-trivial values of global row g, column c (all bits matter).
double value(std::int64_t g, std::int64_t c) {
  return std::ldexp(1.0 + static_cast<double>(g), -3) + 1.0 / static_cast<double>(g + c + 3);
}
std::int64_t ivalue(std::int64_t g, std::int64_t c) {
  return (g + 1) * 1000000007LL * (c + 1) + (1LL << 40);
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Rows this rank holds when rank r holds rows_of(r); returns [first, first + n).
std::pair<std::int64_t, std::int64_t> layout(int (*rows_of)(int)) {
  std::int64_t first = 0;
  for (int q = 0; q < comm_rank(); ++q)
    first += rows_of(q);
  return {first, first + rows_of(comm_rank())};
}

int rows_r_plus_1(int r) {
  return r + 1;
}
int rows_first_empty(int r) {
  return r == 0 ? 0 : 2 * r + 1;
}
int rows_none(int) {
  return 0;
}

/// Writes the standard test datasets for a layout; returns the global row count.
std::int64_t write_datasets(H5File& f, int (*rows_of)(int)) {
  const auto [first, last] = layout(rows_of);
  std::vector<double> radius, stress;
  std::vector<Vec3> position;
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> pair;
  for (std::int64_t g = first; g < last; ++g) {
    radius.push_back(value(g, 0));
    position.push_back({value(g, 0), value(g, 1), value(g, 2)});
    id.push_back(ivalue(g, 0));
    pair.push_back(static_cast<std::int32_t>(2 * g));
    pair.push_back(static_cast<std::int32_t>(-3 * g - 1));
    for (int c = 0; c < 9; ++c)
      stress.push_back(value(g, c));
  }
  f.write_1d("/grains/radius", radius, "m");
  f.write_vec3("/grains/position", position, "m");
  f.write_1d("/grains/id", id);
  f.write_2d("/contacts/pair", pair, 2);
  f.write_2d("/grains/stress", stress, 9, "Pa");
  std::int64_t total = 0;
  for (int q = 0; q < comm_size(); ++q)
    total += rows_of(q);
  return total;
}

/// Checks every dataset written by write_datasets, reading rows [begin, end) and the whole.
void check_datasets(const H5File& f, std::int64_t total, std::int64_t begin, std::int64_t end) {
  CHECK(f.shape("/grains/radius").rows == total);
  CHECK(f.shape("/grains/radius").ndims == 1);
  const DatasetShape ps = f.shape("/grains/position");
  CHECK(ps.rows == total);
  CHECK(ps.cols == 3);
  CHECK(ps.ndims == 2);
  CHECK_FALSE(ps.is_integer);
  CHECK(f.shape("/grains/stress").cols == 9);
  CHECK(f.shape("/grains/id").is_integer);
  CHECK(f.shape("/contacts/pair").element_bytes == 4);
  CHECK(f.read_string_attribute("/grains/stress", "unit") == "Pa");

  const auto radius = f.read_rows<double>("/grains/radius", begin, end);
  const auto position = f.read_vec3_rows("/grains/position", begin, end);
  const auto stress = f.read_rows<double>("/grains/stress", begin, end);
  const auto id = f.read_rows<std::int64_t>("/grains/id", begin, end);
  const auto pair = f.read_rows<std::int32_t>("/contacts/pair", begin, end);
  REQUIRE(radius.size() == static_cast<std::size_t>(end - begin));
  REQUIRE(position.size() == radius.size());
  REQUIRE(stress.size() == 9 * radius.size());
  REQUIRE(id.size() == radius.size());
  REQUIRE(pair.size() == 2 * radius.size());
  int bad = 0;
  for (std::int64_t g = begin; g < end; ++g) {
    const std::size_t i = static_cast<std::size_t>(g - begin);
    bad += !same_bits(radius[i], value(g, 0));
    for (int c = 0; c < 3; ++c)
      bad += !same_bits(position[i][c], value(g, c));
    for (int c = 0; c < 9; ++c)
      bad += !same_bits(stress[9 * i + c], value(g, c));
    bad += id[i] != ivalue(g, 0);
    bad += pair[2 * i] != 2 * g || pair[2 * i + 1] != -3 * g - 1;
  }
  CHECK(bad == 0);

  const auto all = f.read_all<double>("/grains/position");
  REQUIRE(all.size() == static_cast<std::size_t>(3 * total));
  int bad_all = 0;
  for (std::int64_t g = 0; g < total; ++g)
    for (int c = 0; c < 3; ++c)
      bad_all += !same_bits(all[3 * g + c], value(g, c));
  CHECK(bad_all == 0);
}

} // namespace

TEST_CASE("io: distributed datasets round-trip bit-exactly", "[io][mpi]") {
  SharedTempDir tmp;
  const std::string path = tmp.file("rows.h5");
  struct Case {
    const char* name;
    int (*rows_of)(int);
  };
  for (const Case& c :
       {Case{"rank r holds r+1 rows", rows_r_plus_1},
        Case{"rank 0 holds no rows", rows_first_empty}, Case{"no rank holds rows", rows_none}}) {
    INFO(c.name);
    std::int64_t total = 0;
    {
      H5File f = H5File::create(MPI_COMM_WORLD, path, true);
      total = write_datasets(f, c.rows_of);
      f.close();
    }
    const H5File f = H5File::open_read(MPI_COMM_WORLD, path);
    // Read by the even split used at restart, by the written layout, and all on the last rank.
    const auto [b, e] = block_rows(total, comm_rank(), comm_size());
    check_datasets(f, total, b, e);
    const auto [wb, we] = layout(c.rows_of);
    check_datasets(f, total, wb, we);
    const bool last = comm_rank() == comm_size() - 1;
    check_datasets(f, total, last ? 0 : total, total);
  }
}

TEST_CASE("io: block_rows splits evenly and covers every row once", "[io][mpi]") {
  for (std::int64_t total : {0, 1, 5, 6, 7, 100}) {
    std::int64_t next = 0;
    for (int r = 0; r < 3; ++r) {
      const auto [b, e] = block_rows(total, r, 3);
      CHECK(b == next);
      CHECK(e - b >= total / 3);
      CHECK(e - b <= total / 3 + 1);
      next = e;
    }
    CHECK(next == total);
  }
}

TEST_CASE("io: attributes round-trip on root, groups and datasets", "[io][mpi]") {
  SharedTempDir tmp;
  const std::string path = tmp.file("attrs.h5");
  const std::string long_text(100000, 'x'); // above the 64 KiB compact-attribute limit
  {
    H5File f = H5File::create(MPI_COMM_WORLD, path);
    const std::vector<double> local(static_cast<std::size_t>(comm_rank() + 1), 1.5);
    f.write_1d("/grains/radius", local, "m");
    f.write_attribute("/", "title", "wet packing");
    f.write_attribute("/", "empty", "");
    f.write_attribute("/", "long", long_text);
    f.write_attribute("/grains", "kind", std::string("spheres"));
    f.write_attribute("/grains", "density", 2650.125);
    f.write_attribute("/grains", "count", std::int64_t{1} << 40);
    f.write_attribute("/grains", "seed", 7);
    f.write_attribute("/grains", "seed", 8); // replaces
    CHECK_THROWS_AS(f.write_attribute("/nowhere", "a", 1.0), InputError);
    f.commit();
  }
  const H5File f = H5File::open_read(MPI_COMM_WORLD, path);
  CHECK(f.read_string_attribute("/", "title") == "wet packing");
  CHECK(f.read_string_attribute("/", "empty").empty());
  CHECK(f.read_string_attribute("/", "long") == long_text);
  CHECK(f.read_string_attribute("grains", "kind") == "spheres");
  CHECK(same_bits(f.read_double_attribute("/grains", "density"), 2650.125));
  CHECK(f.read_int_attribute("/grains", "count") == (std::int64_t{1} << 40));
  CHECK(f.read_int_attribute("/grains", "seed") == 8);
  CHECK(f.read_double_attribute("/grains", "seed") == 8.0);
  CHECK(f.read_string_attribute("/grains/radius", "unit") == "m");
  CHECK(f.has_attribute("/grains", "kind"));
  CHECK_FALSE(f.has_attribute("/grains", "colour"));
  CHECK(f.exists("/grains/radius"));
  CHECK_FALSE(f.exists("/grains/radius/x"));
  CHECK_FALSE(f.exists("/cells/volume"));
  CHECK_THROWS_WITH(f.read_string_attribute("/grains", "colour"),
                    Catch::Contains(path) && Catch::Contains("colour"));
  CHECK_THROWS_AS(f.read_int_attribute("/grains", "density"), InputError);
  CHECK_THROWS_AS(f.read_string_attribute("/grains", "count"), InputError);
  CHECK_THROWS_AS(f.read_double_attribute("/", "title"), InputError);
}

TEST_CASE("io: provenance round-trips and require_schema rejects other schemas", "[io][mpi]") {
  SharedTempDir tmp;
  const std::string path = tmp.file("prov.h5");
  const Provenance written =
      make_provenance(MPI_COMM_WORLD, {"wetpack-snapshot", 1}, "-scene drainage\n-n 64\n");
  CHECK(written.created_utc.size() == 20);
  CHECK(written.created_utc.back() == 'Z');
  CHECK_FALSE(written.wetpack_version.empty());
  {
    H5File f = H5File::create_atomic(MPI_COMM_WORLD, path);
    write_provenance(f, written);
    f.commit();
  }
  H5File f = H5File::open_read(MPI_COMM_WORLD, path);
  const Provenance back = read_provenance(f);
  CHECK(back.schema_name == written.schema_name);
  CHECK(back.schema_version == 1);
  CHECK(back.wetpack_version == written.wetpack_version);
  CHECK(back.git_commit == written.git_commit);
  CHECK(back.options == written.options);
  CHECK(back.created_utc == written.created_utc);
  const SchemaId s = read_schema(f);
  CHECK(s.name == "wetpack-snapshot");
  CHECK(s.version == 1);
  CHECK_NOTHROW(require_schema(f, "wetpack-snapshot", 1, path));
  CHECK_THROWS_AS(require_schema(f, "wetpack-snapshot", 2, path), InputError);
  CHECK_THROWS_WITH(require_schema(f, "wetpack-snapshot", 2, path),
                    path + ": schema wetpack-snapshot version 1, expected 2");
  CHECK_THROWS_WITH(require_schema(f, "wetpack-checkpoint", 1, path),
                    Catch::Contains(path) && Catch::Contains("expected wetpack-checkpoint"));
}

TEST_CASE("io: bad files give InputError naming the file", "[io][mpi]") {
  SharedTempDir tmp;
  const std::string missing = tmp.file("missing.h5");
  CHECK_THROWS_AS(H5File::open_read(MPI_COMM_WORLD, missing), InputError);
  CHECK_THROWS_WITH(H5File::open_read(MPI_COMM_WORLD, missing), Catch::Contains(missing));

  const std::string text = tmp.file("text.h5");
  if (comm_rank() == 0)
    std::ofstream(text) << "not hdf5\n";
  MPI_Barrier(MPI_COMM_WORLD);
  CHECK_THROWS_WITH(H5File::open_read(MPI_COMM_WORLD, text),
                    Catch::Contains(text) && Catch::Contains("not an HDF5 file"));

  const std::string no_dir = tmp.file("no/such/dir/out.h5");
  CHECK_THROWS_WITH(H5File::create(MPI_COMM_WORLD, no_dir), Catch::Contains(no_dir));

  const std::string plain = tmp.file("plain.h5");
  {
    H5File f = H5File::create(MPI_COMM_WORLD, plain);
    f.write_1d("/x", std::vector<double>(2, 0.5));
    CHECK_THROWS_AS(f.write_1d("/x", std::vector<double>(2, 0.5)), RunError); // exists
    CHECK_THROWS_AS(f.write_2d("/y", std::vector<double>(comm_rank() == 0 ? 4 : 3), 3),
                    RunError); // rank 0's size is not a multiple of 3
  }
  H5File f = H5File::open_read(MPI_COMM_WORLD, plain);
  CHECK_THROWS_WITH(f.read_all<double>("/grains/radius"),
                    Catch::Contains(plain) && Catch::Contains("/grains/radius"));
  CHECK_THROWS_AS(f.read_all<std::int64_t>("/x"), InputError); // float data as integers
  CHECK_THROWS_AS(f.read_rows<double>("/x", 0, 1000), RunError);
  CHECK_THROWS_AS(read_schema(f), InputError);
  CHECK_THROWS_WITH(require_schema(f, "wetpack-snapshot", 1, plain), Catch::Contains(plain));
}

TEST_CASE("io: atomic output leaves no .tmp and refuses to overwrite", "[io][mpi]") {
  SharedTempDir tmp;
  const std::string path = tmp.file("snap.h5");
  const std::string tmp_path = path + ".tmp";
  const std::vector<double> one(static_cast<std::size_t>(comm_rank() + 1), 1.0);
  const std::vector<double> two(static_cast<std::size_t>(comm_rank() + 1), 2.0);
  {
    H5File f = H5File::create_atomic(MPI_COMM_WORLD, path);
    f.write_1d("/v", one);
    MPI_Barrier(MPI_COMM_WORLD);
    CHECK_FALSE(fs::exists(path));
    CHECK(fs::exists(tmp_path));
    f.commit();
  }
  CHECK(fs::exists(path));
  CHECK_FALSE(fs::exists(tmp_path));

  CHECK_THROWS_WITH(H5File::create_atomic(MPI_COMM_WORLD, path), Catch::Contains(path));
  CHECK_THROWS_WITH(H5File::create(MPI_COMM_WORLD, path), Catch::Contains(path));
  CHECK_FALSE(fs::exists(tmp_path));

  { // abandoned before commit (as if an error were thrown): old file intact, no .tmp
    H5File f = H5File::create_atomic(MPI_COMM_WORLD, path, true);
    f.write_1d("/v", two);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  CHECK_FALSE(fs::exists(tmp_path));
  CHECK(H5File::open_read(MPI_COMM_WORLD, path).read_all<double>("/v").at(0) == 1.0);

  { // replaced on request, and only at commit
    H5File f = H5File::create_atomic(MPI_COMM_WORLD, path, true);
    f.write_1d("/v", two);
    CHECK(H5File::open_read(MPI_COMM_WORLD, path).read_all<double>("/v").at(0) == 1.0);
    f.commit();
  }
  CHECK(H5File::open_read(MPI_COMM_WORLD, path).read_all<double>("/v").at(0) == 2.0);
  CHECK_FALSE(fs::exists(tmp_path));

  // A stale .tmp from a crashed run does not block a new atomic write.
  MPI_Barrier(MPI_COMM_WORLD); // every rank has checked the state above
  if (comm_rank() == 0)
    std::ofstream(tmp_path) << "half-written";
  MPI_Barrier(MPI_COMM_WORLD);
  {
    H5File f = H5File::create_atomic(MPI_COMM_WORLD, path, true);
    f.write_1d("/v", one);
    f.commit();
  }
  CHECK_FALSE(fs::exists(tmp_path));
  CHECK(H5File::open_read(MPI_COMM_WORLD, path).read_all<double>("/v").at(0) == 1.0);
}
