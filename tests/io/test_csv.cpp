// encircle/io/csv.hpp: the shared CSV writer — exact bytes, shortest round-trip numbers, quoting,
// errors naming the file.
#include "encircle/io/csv.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <random>

#include "scratch.hpp"

namespace encircle::io {
namespace {

using testing::Scratch;
using testing::slurp;

TEST(CsvNumber, ShortestRoundTripAndNaN) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(2707.0), "2707");
  EXPECT_EQ(format_number(-1.5e-7), "-1.5e-07");
  EXPECT_EQ(format_number(std::nan("")), "nan");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "inf");
  // Property: the text reads back as the same double, over 1000 random values of any magnitude.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> exponent(-300.0, 300.0);
  for (int i = 0; i < 1000; ++i) {
    const double v = std::pow(10.0, exponent(rng)) * (i % 2 ? -1.0 : 1.0);
    const std::string s = format_number(v);
    double back = 0.0;
    std::from_chars(s.data(), s.data() + s.size(), back);
    ASSERT_EQ(back, v) << s;
  }
}

TEST(CsvField, QuotedOnlyWhenItMustBeAndAppended) {
  std::string out = "x,";
  append_field(out, "plain text; with spaces");
  EXPECT_EQ(out, "x,plain text; with spaces");
  for (const char* v : {"a,b", "say \"no\"", "two\nlines", "cr\r"}) {
    std::string q;
    append_field(q, v);
    ASSERT_EQ(q.front(), '"') << v;
    ASSERT_EQ(q.back(), '"') << v;
    // Inside the quotes every '"' is doubled; undoubling gives the field back.
    std::string back;
    for (std::size_t i = 1; i + 1 < q.size(); ++i) {
      if (q[i] == '"') {
        ASSERT_EQ(q[i + 1], '"') << q;
        ++i;
      }
      back += q[i];
    }
    EXPECT_EQ(back, v);
  }
  std::string empty;
  append_field(empty, "");
  EXPECT_EQ(empty, "");
}

TEST(CsvWriter, WritesHeaderAndRowsByteForByte) {
  Scratch dir("csv");
  {
    CsvWriter w(dir / "t.csv", {"t_s", "n", "x_px", "label"});
    w.number(0.25).integer(-3).fixed(1.23456, 3).text("new").end_row();
    w.number(std::nan("")).integer(42).fixed(std::nan(""), 2).text("a,b \"c\"").end_row();
    EXPECT_EQ(w.rows(), 2u);
    w.close();
  }
  EXPECT_EQ(slurp(dir / "t.csv"),
            "t_s,n,x_px,label\n"
            "0.25,-3,1.235,new\n"
            "nan,42,nan,\"a,b \"\"c\"\"\"\n");
}

TEST(CsvWriter, HeaderFromAVectorAndALeftOpenRowIsEndedOnClose) {
  Scratch dir("csv");
  const std::vector<std::string> header{"a", "b"};
  CsvWriter w(dir / "v.csv", header);
  w.number(1).number(2);  // no end_row(): close() ends it
  w.close();
  w.close();  // idempotent
  EXPECT_EQ(slurp(dir / "v.csv"), "a,b\n1,2\n");
}

TEST(CsvWriter, LargeFilesAreWrittenInBlocksWithoutLoss) {
  // 20 000 rows of "i,i/7": more than one 64 kB block; every row is there in order.
  Scratch dir("csv");
  constexpr int kRows = 20000;
  {
    CsvWriter w(dir / "big.csv", {"i", "x"});
    for (int i = 0; i < kRows; ++i) w.integer(i).number(i / 7.0).end_row();
  }  // the destructor closes
  const std::string text = slurp(dir / "big.csv");
  std::size_t lines = 0;
  for (char c : text) lines += c == '\n' ? 1 : 0;
  EXPECT_EQ(lines, static_cast<std::size_t>(kRows + 1));
  EXPECT_NE(text.find("\n19999," + format_number(19999 / 7.0) + "\n"), std::string::npos);
}

TEST(CsvWriter, AnUnwritablePathIsAFileErrorNamingIt) {
  Scratch dir("csv");
  const auto bad = dir / "no_such_folder" / "t.csv";
  try {
    CsvWriter w(bad, {"a"});
    FAIL() << "no exception";
  } catch (const FileError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot open '" + bad.string() + "' for writing");
  }
}

TEST(CsvWriter, WritingAfterCloseIsAnError) {
  Scratch dir("csv");
  CsvWriter w(dir / "c.csv", {"a"});
  w.close();
  w.number(1);
  EXPECT_THROW(w.end_row(), FileError);
}

}  // namespace
}  // namespace encircle::io
