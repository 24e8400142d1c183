// The parallel-append CSV writer (1, 2 and 3 ranks): each rank's rows land in rank order after
// rank 0's header, a shorter rewrite truncates the file, and a path that cannot be created is
// one OutputError naming the file on every rank.
#include <catch2/catch.hpp>
#include <mpi.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/io/csv_writer.hpp"

namespace fs = std::filesystem;
using namespace wetpack;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Rank q's rows: q + 1 lines naming the rank (rank 1 writes none, to cover empty blocks).
std::string rows_of(int q) {
  std::string out;
  if (q == 1)
    return out;
  for (int k = 0; k <= q; ++k)
    out += std::to_string(q) + "," + std::to_string(k) + "\n";
  return out;
}

} // namespace

TEST_CASE("io: write_rank_blocks puts every rank's rows in rank order", "[io][mpi]") {
  const MPI_Comm comm = MPI_COMM_WORLD;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  std::string dir;
  if (rank == 0) {
    dir =
        (fs::temp_directory_path() / ("wetpack_test_blocks_" + std::to_string(getpid()))).string();
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  int len = static_cast<int>(dir.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, comm);
  dir.resize(static_cast<std::size_t>(len));
  MPI_Bcast(dir.data(), len, MPI_CHAR, 0, comm);
  const std::string path = dir + "/table.csv";

  io::write_rank_blocks(comm, path, "rank,k\n", rows_of(rank));
  std::string expected = "rank,k\n";
  for (int q = 0; q < size; ++q)
    expected += rows_of(q);
  CHECK(slurp(path) == expected);

  // A second, shorter table in the same file leaves nothing of the first one behind.
  io::write_rank_blocks(comm, path, "a\n", rank == 0 ? "1\n" : "");
  CHECK(slurp(path) == "a\n1\n");

  // A file that cannot be created: the same OutputError naming it on every rank.
  const std::string bad = dir + "/no/such/dir/table.csv";
  std::string message;
  try {
    io::write_rank_blocks(comm, bad, "x\n", "1\n");
  } catch (const OutputError& e) {
    message = e.what();
  }
  CHECK(message.find(bad) != std::string::npos);
  MPI_Barrier(comm);
  if (rank == 0)
    fs::remove_all(dir);
}
