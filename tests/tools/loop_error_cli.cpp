// loop_error_cli RUN.csv REFERENCE.csv SMIN SMAX: prints scene::loop_error (%.17g) of two
// retention tables, so that tests/unit/check_loop_error.py can hold it against its Python twin.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "wetpack/scene/loop_error.hpp"

namespace {

std::vector<wetpack::scene::StepRecord> read_retention(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::vector<wetpack::scene::StepRecord> records;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#')
      continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');)
      cells.push_back(c);
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k)
      row[header[k]] = cells[k];
    wetpack::scene::StepRecord r;
    r.cycle = std::stoi(row.at("cycle"));
    r.phase = row.at("phase") == "wetting" ? wetpack::transport::Phase::Wetting
                                           : wetpack::transport::Phase::Drainage;
    r.Sr = std::stod(row.at("Sr"));
    r.psi_bar = std::stod(row.at("psi_bar"));
    records.push_back(r);
  }
  return records;
}

} // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: loop_error_cli RUN.csv REFERENCE.csv SMIN SMAX\n");
    return 2;
  }
  try {
    const auto run = read_retention(argv[1]), ref = read_retention(argv[2]);
    std::printf("%.17g\n",
                wetpack::scene::loop_error(run, ref, std::stod(argv[3]), std::stod(argv[4])));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "loop_error_cli: %s\n", e.what());
    return 2;
  }
  return 0;
}
