// MPI test of the XDMF connectivity (issue 14), at 1, 2 and 3 ranks: the vertex rows of ranks
// holding different numbers of grains are 0..n-1 in rank order, so written as /grains/vertex they
// give one Polyvertex cell per grain, and describe_snapshot picks the dataset up.
#include <catch2/catch.hpp>
#include <mpi.h>
#include <unistd.h>

#include <filesystem>

#include "wetpack/io/hdf5_file.hpp"
#include "wetpack/io/xdmf.hpp"

using namespace wetpack;

TEST_CASE("io: vertex connectivity rows are 0..n-1 over the ranks and reach the XDMF",
          "[io][mpi]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const std::int64_t local = 2 + 3 * rank; // 2, 5, 8, ... grains on ranks 0, 1, 2, ...
  const auto rows = io::vertex_connectivity_rows(MPI_COMM_WORLD, local);
  REQUIRE(static_cast<std::int64_t>(rows.size()) == local);
  std::int64_t first = 0;
  for (int r = 0; r < rank; ++r)
    first += 2 + 3 * r;
  for (std::int64_t k = 0; k < local; ++k)
    CHECK(rows[static_cast<std::size_t>(k)] == first + k);

  long long pid = getpid();
  MPI_Bcast(&pid, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("wetpack_test_conn_" + std::to_string(pid) + ".h5"))
                               .string();
  {
    io::H5File f = io::H5File::create(MPI_COMM_WORLD, path, true);
    f.write_2d("/grains/vertex", rows, 1);
    f.write_vec3("/grains/position", std::vector<Vec3>(static_cast<std::size_t>(local)));
    f.close();
  }
  const io::H5File f = io::H5File::open_read(MPI_COMM_WORLD, path);
  const auto all = f.read_all<std::int64_t>("/grains/vertex");
  for (std::size_t k = 0; k < all.size(); ++k)
    CHECK(all[k] == static_cast<std::int64_t>(k));
  const auto snap = io::describe_snapshot(f, "c.h5", "/grains/position", {});
  CHECK(snap.connectivity_dataset == "/grains/vertex");
  CHECK(io::xdmf_snapshot_text(snap).find("c.h5:/grains/vertex</DataItem>") != std::string::npos);
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0)
    std::filesystem::remove(path);
}
