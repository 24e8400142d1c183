// CSV table writer for run summaries (one row per step or per protocol stage), used by
// rank 0 only. Doubles are written with "%.17g", enough digits for strtod to give back the
// identical double; every row is flushed at once so a crashed run leaves every completed row
// readable. Files are created new: an existing file is refused unless overwrite is asked for.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace wetpack::io {

/// Collective: writes rank 0's `header` and then every rank's `rows` (complete lines) in rank
/// order into `path`, created or truncated. Each rank writes its own block through MPI-IO at
/// the offset an exclusive scan of the block sizes gives, so a per-cell or per-grain table is
/// never gathered on one rank. OutputError naming the file on every rank if any rank fails.
void write_rank_blocks(MPI_Comm comm, const std::string& path, const std::string& header,
                       const std::string& rows);

/// One cell of a row: a real, an integer (step counters, ids) or text.
using CsvValue = std::variant<double, std::int64_t, std::string>;

/// "%.17g" text of `v` (round-trips through strtod bit-exactly; "inf"/"nan" for non-finite).
std::string format_double(double v);

/// Writes a header line and rows of comma-separated values; RFC 4180 quoting of text cells
/// that hold a comma, a quote or a line break. Not thread-safe; owns its FILE.
class CsvWriter {
public:
  /// Creates `path` and writes the header `columns` (at least one), after the comment lines
  /// of `preamble` ("# ..." lines, each ending in a newline) if any. InputError naming the
  /// file if it exists and `overwrite` is false, or it cannot be created.
  CsvWriter(const std::string& path, const std::vector<std::string>& columns,
            bool overwrite = false, const std::string& preamble = {});

  /// Collective on `comm`: rank 0 creates the writer, the others get std::nullopt; if rank 0
  /// fails, every rank throws the same InputError.
  static std::optional<CsvWriter> open_on_rank0(MPI_Comm comm, const std::string& path,
                                                const std::vector<std::string>& columns,
                                                bool overwrite = false,
                                                const std::string& preamble = {});

  /// Writes one row of doubles and flushes; RunError (naming the file) if the number of
  /// values differs from the number of columns or the write fails.
  void write_row(std::span<const double> values);
  /// Writes one row of mixed cells and flushes; same errors as above.
  void write_row(const std::vector<CsvValue>& values);

  const std::string& path() const { return path_; }
  std::size_t column_count() const { return columns_; }
  /// Data rows written so far (the header not counted).
  std::int64_t rows_written() const { return rows_; }

private:
  void write_line(const std::string& line);

  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::string path_;
  std::size_t columns_ = 0;
  std::int64_t rows_ = 0;
  std::unique_ptr<std::FILE, Closer> file_;
};

} // namespace wetpack::io
