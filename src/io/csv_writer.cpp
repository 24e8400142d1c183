// CSV table writer: header line, "%.17g" doubles, flush after every row, create-new mode.
#include "wetpack/io/csv_writer.hpp"

#include <cerrno>
#include <cstring>

#include "root_check.hpp"
#include "wetpack/core/error.hpp"

namespace wetpack::io {

namespace {

/// Text cell, quoted (with doubled quotes) when it holds a separator, a quote or a newline.
std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos)
    return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"')
      out += '"';
    out += c;
  }
  return out + '"';
}

} // namespace

void write_rank_blocks(MPI_Comm comm, const std::string& path, const std::string& header,
                       const std::string& rows) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::string& mine = rank == 0 ? header + rows : rows;
  long long size = static_cast<long long>(mine.size()), offset = 0;
  MPI_Exscan(&size, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm);
  if (rank == 0)
    offset = 0;
  // MPI-IO calls return their errors (files default to MPI_ERRORS_RETURN).
  MPI_File fh = MPI_FILE_NULL;
  int rc = MPI_File_open(comm, path.c_str(), MPI_MODE_CREATE | MPI_MODE_WRONLY, MPI_INFO_NULL, &fh);
  if (!detail::all_ranks_ok(comm, rc == MPI_SUCCESS)) {
    if (rc == MPI_SUCCESS)
      MPI_File_close(&fh);
    throw OutputError(path + ": cannot create file");
  }
  rc = MPI_File_set_size(fh, 0);
  MPI_Status status;
  if (rc == MPI_SUCCESS)
    rc = MPI_File_write_at_all(fh, static_cast<MPI_Offset>(offset), mine.data(),
                               static_cast<int>(mine.size()), MPI_CHAR, &status);
  const int closed = MPI_File_close(&fh);
  if (!detail::all_ranks_ok(comm, rc == MPI_SUCCESS && closed == MPI_SUCCESS))
    throw OutputError(path + ": write failed");
}

std::string format_double(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& columns,
                     bool overwrite, const std::string& preamble)
    : path_(path), columns_(columns.size()) {
  if (columns.empty())
    throw RunError(path + ": a CSV table needs at least one column");
  // "x" (C11): fail instead of truncating when the file exists.
  std::FILE* f = std::fopen(path.c_str(), overwrite ? "w" : "wx");
  if (!f) {
    if (errno == EEXIST)
      throw InputError(path + ": file exists; refusing to overwrite it (ask for overwrite)");
    throw InputError(path + ": cannot create file: " + std::strerror(errno));
  }
  file_.reset(f);
  if (!preamble.empty() && std::fputs(preamble.c_str(), f) < 0)
    throw OutputError(path + ": cannot write: " + std::strerror(errno));
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i)
      header += ',';
    header += quote(columns[i]);
  }
  write_line(header);
}

std::optional<CsvWriter> CsvWriter::open_on_rank0(MPI_Comm comm, const std::string& path,
                                                  const std::vector<std::string>& columns,
                                                  bool overwrite, const std::string& preamble) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::optional<CsvWriter> writer;
  int status = 0;
  std::string message;
  if (rank == 0) {
    try {
      writer.emplace(path, columns, overwrite, preamble);
    } catch (const std::exception& e) {
      status = 1;
      message = e.what();
    }
  }
  detail::throw_if_root_failed<InputError>(comm, status, message);
  return writer;
}

void CsvWriter::write_row(std::span<const double> values) {
  if (values.size() != columns_)
    throw RunError(path_ + ": row of " + std::to_string(values.size()) + " values for " +
                   std::to_string(columns_) + " columns");
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i)
      line += ',';
    line += format_double(values[i]);
  }
  write_line(line);
  ++rows_;
}

void CsvWriter::write_row(const std::vector<CsvValue>& values) {
  if (values.size() != columns_)
    throw RunError(path_ + ": row of " + std::to_string(values.size()) + " values for " +
                   std::to_string(columns_) + " columns");
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i)
      line += ',';
    const CsvValue& v = values[i];
    if (const double* d = std::get_if<double>(&v))
      line += format_double(*d);
    else if (const std::int64_t* n = std::get_if<std::int64_t>(&v))
      line += std::to_string(*n);
    else
      line += quote(std::get<std::string>(v));
  }
  write_line(line);
  ++rows_;
}

void CsvWriter::write_line(const std::string& line) {
  if (std::fputs(line.c_str(), file_.get()) < 0 || std::fputc('\n', file_.get()) == EOF ||
      std::fflush(file_.get()) != 0)
    throw OutputError(path_ + ": write failed: " + std::strerror(errno));
}

} // namespace wetpack::io
