// Unit tests of the CSV writer: header line, "%.17g" doubles that strtod turns back into the
// identical bits, rows readable while the writer is still open (flushed), create-new mode,
// quoting of text cells, and rejection of rows of the wrong width.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "wetpack/core/error.hpp"
#include "wetpack/io/csv_writer.hpp"

namespace fs = std::filesystem;
using namespace wetpack;
using namespace wetpack::io;

namespace {

struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("wetpack_test_csv_" + std::to_string(getpid()));
  TempDir() {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~TempDir() { fs::remove_all(dir); }
  std::string file(const std::string& name) const { return (dir / name).string(); }
};

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    lines.push_back(line);
  return lines;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');)
    cells.push_back(cell);
  return cells;
}

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof v);
  return b;
}

} // namespace

TEST_CASE("io: CSV header and %.17g doubles round-trip bit-exactly", "[io][csv]") {
  TempDir tmp;
  const std::string path = tmp.file("table.csv");
  std::vector<double> values = {0.1,
                                1.0 / 3.0,
                                -0.0,
                                0.0,
                                DBL_MAX,
                                DBL_MIN,
                                std::numeric_limits<double>::denorm_min(),
                                -2.5e-300,
                                std::nextafter(1.0, 2.0),
                                6.02214076e23};
  std::mt19937_64 rng(42);
  std::uniform_int_distribution<std::uint64_t> any;
  while (values.size() < 1000) { // random finite bit patterns
    const std::uint64_t b = any(rng);
    double v = 0.0;
    std::memcpy(&v, &b, sizeof v);
    if (std::isfinite(v))
      values.push_back(v);
  }
  {
    CsvWriter csv(path, {"step", "value", "twice"});
    for (std::size_t i = 0; i < values.size(); ++i) {
      const double row[3] = {static_cast<double>(i), values[i], 2.0 * values[i]};
      csv.write_row(row);
    }
    CHECK(csv.rows_written() == static_cast<std::int64_t>(values.size()));
  }
  const auto lines = lines_of(path);
  REQUIRE(lines.size() == values.size() + 1);
  CHECK(lines[0] == "step,value,twice");
  int mismatches = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto cells = split(lines[i + 1]);
    REQUIRE(cells.size() == 3);
    mismatches += bits(std::strtod(cells[1].c_str(), nullptr)) != bits(values[i]);
    mismatches += bits(std::strtod(cells[2].c_str(), nullptr)) != bits(2.0 * values[i]);
    mismatches += std::strtod(cells[0].c_str(), nullptr) != static_cast<double>(i);
  }
  CHECK(mismatches == 0);
  CHECK(format_double(0.1) == "0.10000000000000001");
  CHECK(format_double(std::numeric_limits<double>::infinity()) == "inf");
}

TEST_CASE("io: CSV rows are flushed at once and mixed cells are quoted", "[io][csv]") {
  TempDir tmp;
  const std::string path = tmp.file("mixed.csv");
  CsvWriter csv(path, {"step", "stage", "saturation"});
  csv.write_row({std::int64_t{7}, std::string("drain, slow"), 0.25});
  csv.write_row({8, "say \"wet\"", 1.0 / 3.0});
  // Read while the writer is still open: both rows must already be on disk.
  const auto lines = lines_of(path);
  REQUIRE(lines.size() == 3);
  CHECK(lines[1] == "7,\"drain, slow\",0.25");
  CHECK(lines[2] == "8,\"say \"\"wet\"\"\",0.33333333333333331");
  CHECK_THROWS_AS(csv.write_row({1.0, 2.0}), RunError);
  const double four[4] = {1, 2, 3, 4};
  CHECK_THROWS_WITH(csv.write_row(four), Catch::Contains(path));
  CHECK(csv.rows_written() == 2);
}

TEST_CASE("io: CSV create-new mode refuses to overwrite unless asked", "[io][csv]") {
  TempDir tmp;
  const std::string path = tmp.file("once.csv");
  {
    CsvWriter csv(path, {"a"});
    csv.write_row({1.0});
  }
  CHECK_THROWS_AS(CsvWriter(path, {"a"}), InputError);
  CHECK_THROWS_WITH(CsvWriter(path, {"a"}), Catch::Contains(path));
  CHECK(lines_of(path).size() == 2); // untouched
  { CsvWriter csv(path, {"b"}, true); }
  CHECK(lines_of(path) == std::vector<std::string>{"b"});
  const std::string no_dir = tmp.file("missing/dir/x.csv");
  CHECK_THROWS_WITH(CsvWriter(no_dir, {"a"}), Catch::Contains(no_dir));
  auto on_root = CsvWriter::open_on_rank0(MPI_COMM_SELF, tmp.file("root.csv"), {"t"});
  CHECK(on_root.has_value());
  CHECK_THROWS_AS(CsvWriter::open_on_rank0(MPI_COMM_SELF, path, {"t"}), InputError);
}
