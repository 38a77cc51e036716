#pragma once
/// @file
/// CSV files written row by row — the one writer behind metrics.csv, the offline tools' tables and
/// the evaluation CSVs. Numbers are written in their shortest round-trip form (std::to_chars:
/// reading the text back gives the same double), NaN as "nan", so a file written twice from the
/// same values is byte-identical. Fields are separated by ',' and rows end in '\n'; a text field
/// holding ',', '"' or a line break is quoted (RFC 4180).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>

#include "encircle/io/error.hpp"

namespace encircle::io {

/// Appends `v` in shortest round-trip form ("nan" for NaN, "inf" / "-inf").
void append_number(std::string& out, double v);
/// `v` in shortest round-trip form (see append_number).
std::string format_number(double v);
/// Appends the text field `v`, quoted (RFC 4180: '"' doubled) when it holds ',', '"', '\r' or
/// '\n' — the rule CsvWriter::text applies, for tables built in memory (experiment's results).
void append_field(std::string& out, std::string_view v);

/// Writes one CSV file. Fields are appended to the current row; end_row() closes it. Output is
/// buffered and written in blocks; close() (or the destructor, which cannot report) flushes.
class CsvWriter {
 public:
  /// Creates (truncates) `path` and writes the header row. Throws FileError naming the path.
  CsvWriter(std::filesystem::path path, std::span<const std::string> header);
  CsvWriter(std::filesystem::path path, std::initializer_list<std::string_view> header);
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter();

  /// A number in shortest round-trip form.
  CsvWriter& number(double v);
  /// A number with `decimals` digits after the point ("%.*f"); NaN as "nan".
  CsvWriter& fixed(double v, int decimals);
  /// An integer.
  CsvWriter& integer(std::int64_t v);
  /// A text field, quoted when it holds ',', '"', '\r' or '\n'.
  CsvWriter& text(std::string_view v);
  /// Ends the current row. Throws FileError naming the file when a block cannot be written.
  void end_row();
  /// Rows written so far (the header excluded).
  std::uint64_t rows() const { return rows_; }
  const std::filesystem::path& path() const { return path_; }
  /// Flushes and closes; throws FileError naming the file on a write error. Idempotent.
  void close();

 private:
  void open();
  void end_header();
  void separator();
  void write_block();
  std::filesystem::path path_;
  std::ofstream out_;
  std::string buffer_;
  bool row_empty_ = true;
  std::uint64_t rows_ = 0;
};

}  // namespace encircle::io
