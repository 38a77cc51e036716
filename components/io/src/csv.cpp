#include "encircle/io/csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace encircle::io {
namespace {

constexpr std::size_t kBlockBytes = 1 << 16;

}  // namespace

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

void append_field(std::string& out, std::string_view v) {
  if (v.find_first_of(",\"\r\n") == std::string_view::npos) {
    out += v;
    return;
  }
  out += '"';
  for (const char c : v) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

std::string format_number(double v) {
  std::string s;
  append_number(s, v);
  return s;
}

CsvWriter::CsvWriter(std::filesystem::path path, std::span<const std::string> header)
    : path_(std::move(path)) {
  open();
  for (const auto& h : header) text(h);
  end_header();
}

CsvWriter::CsvWriter(std::filesystem::path path, std::initializer_list<std::string_view> header)
    : path_(std::move(path)) {
  open();
  for (const auto h : header) text(h);
  end_header();
}

void CsvWriter::open() {
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw FileError("cannot open '" + path_.string() + "' for writing");
}

void CsvWriter::end_header() {
  buffer_ += '\n';
  row_empty_ = true;
}

CsvWriter::~CsvWriter() {
  try {
    close();
  } catch (const FileError&) {
    // A destructor cannot report; call close() to see write errors.
  }
}

void CsvWriter::separator() {
  if (!row_empty_) buffer_ += ',';
  row_empty_ = false;
}

CsvWriter& CsvWriter::number(double v) {
  separator();
  append_number(buffer_, v);
  return *this;
}

CsvWriter& CsvWriter::fixed(double v, int decimals) {
  separator();
  if (std::isnan(v)) {
    buffer_ += "nan";
    return *this;
  }
  char buf[400];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  buffer_.append(buf, static_cast<std::size_t>(std::max(0, std::min<int>(n, sizeof buf - 1))));
  return *this;
}

CsvWriter& CsvWriter::integer(std::int64_t v) {
  separator();
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  buffer_.append(buf, res.ptr);
  return *this;
}

CsvWriter& CsvWriter::text(std::string_view v) {
  separator();
  append_field(buffer_, v);
  return *this;
}

void CsvWriter::end_row() {
  if (!out_.is_open()) throw FileError("'" + path_.string() + "' is already closed");
  buffer_ += '\n';
  row_empty_ = true;
  ++rows_;
  if (buffer_.size() >= kBlockBytes) write_block();
}

void CsvWriter::write_block() {
  if (!out_.is_open()) throw FileError("'" + path_.string() + "' is already closed");
  out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  buffer_.clear();
  if (!out_) throw FileError("failed writing '" + path_.string() + "'");
}

void CsvWriter::close() {
  if (!out_.is_open()) return;
  if (!row_empty_) end_row();  // a row left open is ended, not lost
  write_block();
  out_.close();
  if (!out_) throw FileError("failed writing '" + path_.string() + "'");
}

}  // namespace encircle::io
