// CdrDecoder on samples whose bytes and printed form are worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "c_sample.hpp"
#include "encircle/core/check.hpp"
#include "encircle/idl/encircle.h"
#include "encircle/idl/sensor_msgs.h"
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/type_registry.hpp"

namespace encircle::introspection {
namespace {

using testing::cyclone_serialize;

const TypeRegistry& registry() {
  static const TypeRegistry r = TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  return r;
}

char* str(const char* s) {
  return const_cast<char*>(s);
}

/// Little-endian CDR bytes built by hand: header 00 01 00 00, then appended values.
struct Bytes {
  std::vector<std::uint8_t> b{0x00, 0x01, 0x00, 0x00};
  template <class T>
  Bytes& put(T v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof v);
    return *this;
  }
  Bytes& pad_to(std::size_t absolute) {
    b.resize(absolute, 0);
    return *this;
  }
  Bytes& raw(std::initializer_list<std::uint8_t> v) {
    b.insert(b.end(), v);
    return *this;
  }
};

sensor_msgs_msg_dds__CompressedImage_ jpeg_image(std::vector<std::uint8_t>& data) {
  sensor_msgs_msg_dds__CompressedImage_ img{};
  img.header.stamp.sec = 12;
  img.header.stamp.nanosec = 500;
  img.header.frame_id = str("r1/camera");
  img.format = str("jpeg");
  data = {0xff, 0xd8, 0xff, 0xe0};
  for (std::uint8_t i = 0; i < 16; ++i) data.push_back(i);
  img.data._length = img.data._maximum = static_cast<std::uint32_t>(data.size());
  img.data._buffer = data.data();
  return img;
}

TEST(CdrHand, CompressedImageLayoutIsPlainCdr) {
  // header 0-3 | sec 4-7 | nanosec 8-11 | frame_id len=10 12-15, "r1/camera\0" 16-25 |
  // pad 26-27 | format len=5 28-31, "jpeg\0" 32-36 | pad 37-39 | data count=20 40-43, bytes 44-63.
  std::vector<std::uint8_t> data;
  const auto img = jpeg_image(data);
  const auto bytes = cyclone_serialize(sensor_msgs_msg_dds__CompressedImage__desc, &img);
  ASSERT_EQ(bytes.size(), 64u);
  EXPECT_EQ(bytes[12], 10);
  EXPECT_EQ(bytes[28], 5);
  EXPECT_EQ(bytes[40], 20);
  EXPECT_EQ(bytes[44], 0xff);
  const CdrDecoder dec(registry(), "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_EQ(dec.decoded_size(bytes), 64u);
}

TEST(CdrHand, CompressedImageYamlAbbreviatesBytes) {
  std::vector<std::uint8_t> data;
  const auto img = jpeg_image(data);
  const auto bytes = cyclone_serialize(sensor_msgs_msg_dds__CompressedImage__desc, &img);
  const CdrDecoder dec(registry(), "sensor_msgs::msg::dds_::CompressedImage_");
  // 20 data bytes, default max_byte_elements = 16: ff d8 ff e0 then 00..0b are shown.
  EXPECT_EQ(dec.to_yaml(bytes),
            "header:\n"
            "  stamp:\n"
            "    sec: 12\n"
            "    nanosec: 500\n"
            "  frame_id: \"r1/camera\"\n"
            "format: \"jpeg\"\n"
            "data: [0xff, 0xd8, 0xff, 0xe0, 0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, "
            "0x09, 0x0a, "
            "0x0b]  # 20 elements, first 16 shown\n");
}

TEST(CdrHand, CompressedImageFieldsExtract) {
  std::vector<std::uint8_t> data;
  const auto img = jpeg_image(data);
  const auto bytes = cyclone_serialize(sensor_msgs_msg_dds__CompressedImage__desc, &img);
  const CdrDecoder dec(registry(), "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_EQ(dec.extract(bytes, "header.stamp.sec").as_int64(), 12);
  EXPECT_EQ(dec.extract(bytes, "header.stamp.nanosec").as_uint64(), 500u);
  EXPECT_EQ(dec.extract(bytes, "header.frame_id").as_string(), "r1/camera");
  EXPECT_EQ(dec.extract(bytes, "data[19]").as_uint64(), 15u);
  EXPECT_THROW(dec.extract(bytes, "data[20]"), CdrError);  // beyond the 20 elements
}

encircle_msg_FrameSet frame_set(encircle_msg_CameraFrame (&frames)[2], std::uint8_t (&pixels)[2],
                                char* (&silent)[1]) {
  encircle_msg_FrameSet fs{};
  fs.header.stamp.sec = 1;
  fs.header.stamp.nanosec = 2;
  fs.header.seq = 7;
  fs.header.frame_id = str("world");
  frames[0] = encircle_msg_CameraFrame{};
  frames[0].camera = str("r1");
  frames[0].header.stamp.sec = 1;
  frames[0].header.frame_id = str("r1/camera");
  frames[0].format = str("jpeg");
  pixels[0] = 1;
  pixels[1] = 2;
  frames[0].data._length = frames[0].data._maximum = 2;
  frames[0].data._buffer = pixels;
  frames[1] = encircle_msg_CameraFrame{};
  frames[1].camera = str("r2");
  frames[1].header.stamp.nanosec = 999;
  frames[1].header.frame_id = str("");
  frames[1].format = str("png");
  fs.frames._length = fs.frames._maximum = 2;
  fs.frames._buffer = frames;
  silent[0] = str("r3");
  fs.silent_cameras._length = fs.silent_cameras._maximum = 1;
  fs.silent_cameras._buffer = silent;
  fs.spread_s = 0.25;
  return fs;
}

TEST(CdrHand, FrameSetPrintsNestedSequencesAsYamlBlocks) {
  encircle_msg_CameraFrame frames[2];
  std::uint8_t pixels[2];
  char* silent[1];
  const auto fs = frame_set(frames, pixels, silent);
  const auto bytes = cyclone_serialize(encircle_msg_FrameSet_desc, &fs);
  const CdrDecoder dec(registry(), "encircle::msg::FrameSet");
  EXPECT_EQ(dec.to_yaml(bytes),
            "header:\n"
            "  stamp:\n"
            "    sec: 1\n"
            "    nanosec: 2\n"
            "  seq: 7\n"
            "  frame_id: \"world\"\n"
            "frames:\n"
            "  - camera: \"r1\"\n"
            "    header:\n"
            "      stamp:\n"
            "        sec: 1\n"
            "        nanosec: 0\n"
            "      frame_id: \"r1/camera\"\n"
            "    format: \"jpeg\"\n"
            "    data: [0x01, 0x02]\n"
            "  - camera: \"r2\"\n"
            "    header:\n"
            "      stamp:\n"
            "        sec: 0\n"
            "        nanosec: 999\n"
            "      frame_id: \"\"\n"
            "    format: \"png\"\n"
            "    data: []\n"
            "silent_cameras: [\"r3\"]\n"
            "spread_s: 0.25\n");
}

TEST(CdrHand, LongStructSequencesAreCutWithACountComment) {
  encircle_msg_CameraFrame frames[2];
  std::uint8_t pixels[2];
  char* silent[1];
  const auto fs = frame_set(frames, pixels, silent);
  const auto bytes = cyclone_serialize(encircle_msg_FrameSet_desc, &fs);
  PrintOptions o;
  o.max_elements = 1;
  const std::string y = CdrDecoder(registry(), "encircle::msg::FrameSet").to_yaml(bytes, o);
  EXPECT_NE(y.find("  # ... 1 more elements not shown (2 in all)\nsilent_cameras: [\"r3\"]\n"),
            std::string::npos)
      << y;
  EXPECT_EQ(y.find("\"r2\""), std::string::npos) << y;
}

TEST(CdrHand, FrameSetExtractsThroughSequenceIndices) {
  encircle_msg_CameraFrame frames[2];
  std::uint8_t pixels[2];
  char* silent[1];
  const auto fs = frame_set(frames, pixels, silent);
  const auto bytes = cyclone_serialize(encircle_msg_FrameSet_desc, &fs);
  const CdrDecoder dec(registry(), "encircle::msg::FrameSet");
  EXPECT_EQ(dec.extract(bytes, "header.seq").as_uint64(), 7u);
  EXPECT_EQ(dec.extract(bytes, "frames[1].header.stamp.nanosec").as_uint64(), 999u);
  EXPECT_EQ(dec.extract(bytes, "frames[1].format").as_string(), "png");
  EXPECT_EQ(dec.extract(bytes, "silent_cameras[0]").as_string(), "r3");
  EXPECT_DOUBLE_EQ(dec.extract(bytes, "spread_s").as_double(), 0.25);
  try {
    dec.extract(bytes, "frames[2].camera");
    FAIL() << "index beyond the sequence";
  } catch (const CdrError& e) {
    EXPECT_EQ(e.path(), "frames");
    EXPECT_NE(e.message().find("index 2 is beyond the sequence's 2 elements"), std::string::npos)
        << e.what();
  }
}

TEST(CdrHand, TargetEstimateArraysAndLateFieldsExtract) {
  encircle_msg_TargetEstimate t{};
  t.header.frame_id = str("world");
  t.position.x = 1.5;
  for (int i = 0; i < 9; ++i) t.position_covariance[i] = 0.1 * i;
  t.height_m = 0.86;
  t.num_points_used = 40;
  t.state = 1;
  t.last_observed.sec = 77;
  const auto bytes = cyclone_serialize(encircle_msg_TargetEstimate_desc, &t);
  const CdrDecoder dec(registry(), "encircle::msg::TargetEstimate");
  EXPECT_EQ(dec.extract(bytes, "position_covariance[8]").as_double(), 0.1 * 8);
  EXPECT_EQ(dec.extract(bytes, "position.x").as_double(), 1.5);
  EXPECT_EQ(dec.extract(bytes, "height_m").as_double(), 0.86);
  EXPECT_EQ(dec.extract(bytes, "state").as_uint64(), 1u);
  EXPECT_EQ(dec.extract(bytes, "last_observed.sec").as_int64(), 77);
}

// ---- hand-made bytes -------------------------------------------------------------------------

const TypeRegistry& small() {
  static const TypeRegistry r = TypeRegistry::from_text(
      "module t {\n"
      "  @final struct B { boolean flag; string name; sequence<double> values; };\n"
      "  @final struct A { uint8 a; double b; };\n"
      "  @final struct F { double a; float b; double c; double d; };\n"
      "  @final struct N { sequence<sequence<int16> > rows; int16 grid[2][3]; };\n"
      "};\n",
      "small.idl");
  return r;
}

TEST(CdrHand, DoubleIsAlignedToEightFromThePayloadStart) {
  // a at byte 4; b is at payload offset 8 (absolute 12), not absolute 8: alignment counts from
  // the byte after the 4-byte encapsulation header.
  Bytes b;
  b.put<std::uint8_t>(9).pad_to(12).put(2.5);
  const CdrDecoder dec(small(), "t::A");
  EXPECT_EQ(dec.extract(b.b, "b").as_double(), 2.5);
  EXPECT_EQ(dec.decoded_size(b.b), 20u);
}

TEST(CdrHand, BigEndianIsDecoded) {
  // CDR_BE header 00 00; uint8 a = 1 at byte 4; double 1.0 = 3f f0 00.. big-endian at byte 12.
  std::vector<std::uint8_t> b = {0x00, 0x00, 0x00, 0x00, 0x01, 0, 0, 0, 0, 0,
                                 0,    0,    0x3f, 0xf0, 0,    0, 0, 0, 0, 0};
  EXPECT_EQ(CdrDecoder(small(), "t::A").extract(b, "b").as_double(), 1.0);
}

TEST(CdrHand, BooleanOtherThanZeroOrOneIsGarbled) {
  Bytes b;
  b.put<std::uint8_t>(2)
      .pad_to(8)
      .put<std::uint32_t>(1)
      .put<std::uint8_t>(0)
      .pad_to(16)
      .put<std::uint32_t>(0);
  const auto err = CdrDecoder(small(), "t::B").validate(b.b);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->path(), "flag");
  EXPECT_EQ(err->offset(), 4u);
  EXPECT_STREQ(err->what(), "cdr t::B field flag at byte 4: boolean has value 2 (must be 0 or 1)");
}

TEST(CdrHand, StringWithoutNulIsGarbled) {
  // flag 1 | pad 5-7 | len 3 at 8 | "abc" 12-14: byte 14 should be the NUL.
  Bytes b;
  b.put<std::uint8_t>(1).pad_to(8).put<std::uint32_t>(3).raw({'a', 'b', 'c'});
  const auto err = CdrDecoder(small(), "t::B").validate(b.b);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->path(), "name");
  EXPECT_EQ(err->offset(), 14u);
}

TEST(CdrHand, StringWithANulInsideIsGarbled) {
  // len 4 at 8 | "a" NUL "b" NUL at 12-15: a C reader would see "a" (found by fuzz_cdr: the
  // decoder accepted it and its JSON could not be encoded back).
  Bytes b;
  b.put<std::uint8_t>(1).pad_to(8).put<std::uint32_t>(4).raw({'a', 0, 'b', 0});
  const auto err = CdrDecoder(small(), "t::B").validate(b.b);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->path(), "name");
  EXPECT_EQ(err->offset(), 13u);
  EXPECT_NE(err->message().find("holds a NUL before its terminator"), std::string::npos);
}

TEST(CdrHand, ZeroLengthStringIsGarbled) {
  Bytes b;
  b.put<std::uint8_t>(1).pad_to(8).put<std::uint32_t>(0);
  const auto err = CdrDecoder(small(), "t::B").validate(b.b);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->offset(), 8u);
  EXPECT_NE(err->message().find("string length 0"), std::string::npos);
}

TEST(CdrHand, HugeSequenceCountIsRejectedBeforeReading) {
  // flag 0 | name len 1 "\0" at 8-12 | pad 13-15 | count 0xffffffff at 16: needs 8 * 2^32 bytes.
  Bytes b;
  b.put<std::uint8_t>(0)
      .pad_to(8)
      .put<std::uint32_t>(1)
      .put<std::uint8_t>(0)
      .pad_to(16)
      .put<std::uint32_t>(0xffffffffu);
  const auto err = CdrDecoder(small(), "t::B").validate(b.b);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->path(), "values");
  EXPECT_EQ(err->offset(), 16u);
  EXPECT_NE(err->message().find("sequence length 4294967295"), std::string::npos) << err->what();
}

TEST(CdrHand, Xcdr2AndParameterListEncapsulationsAreRefused) {
  const CdrDecoder dec(small(), "t::A");
  std::vector<std::uint8_t> xcdr2 = {0x00, 0x07, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  ASSERT_TRUE(dec.validate(xcdr2));
  EXPECT_NE(dec.validate(xcdr2)->message().find("XCDR2"), std::string::npos);
  std::vector<std::uint8_t> pl = {0x00, 0x03, 0, 0};
  ASSERT_TRUE(dec.validate(pl));
  EXPECT_NE(dec.validate(pl)->message().find("PL_CDR"), std::string::npos);
}

TEST(CdrHand, TrailingBytesBeyondPaddingMeanAWrongType) {
  // t::A occupies 20 bytes; up to 3 bytes of padding may follow, 8 may not.
  Bytes ok;
  ok.put<std::uint8_t>(1).pad_to(12).put(1.0).pad_to(23);
  EXPECT_FALSE(CdrDecoder(small(), "t::A").validate(ok.b));
  Bytes bad;
  bad.put<std::uint8_t>(1).pad_to(12).put(1.0).pad_to(28);
  const auto err = CdrDecoder(small(), "t::A").validate(bad.b);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->offset(), 20u);
  EXPECT_NE(err->message().find("8 bytes left"), std::string::npos);
}

TEST(CdrHand, NonFiniteAndIntegralFloatsPrintAsYaml) {
  // a at 4, b at 12 (float, 4-aligned), c at 20 (8-aligned from payload: 16 -> absolute 20), d
  // at 28.
  Bytes b;
  b.put(std::numeric_limits<double>::quiet_NaN())
      .put(-std::numeric_limits<float>::infinity())
      .pad_to(20)
      .put(1.0)
      .put(0.1);
  EXPECT_EQ(CdrDecoder(small(), "t::F").to_yaml(b.b), "a: .nan\nb: -.inf\nc: 1.0\nd: 0.1\n");
}

TEST(CdrHand, NestedSequencesAndMultiDimensionalArrays) {
  // rows = [[1, 2], []] ; grid = [[1,2,3],[4,5,6]] (row-major, inline).
  Bytes b;
  b.put<std::uint32_t>(2)
      .put<std::uint32_t>(2)
      .put<std::int16_t>(1)
      .put<std::int16_t>(2)
      .put<std::uint32_t>(0);
  for (std::int16_t v = 1; v <= 6; ++v) b.put(v);
  const CdrDecoder dec(small(), "t::N");
  EXPECT_EQ(dec.to_yaml(b.b), "rows:\n  - [1, 2]\n  - []\ngrid:\n  - [1, 2, 3]\n  - [4, 5, 6]\n");
  EXPECT_EQ(dec.extract(b.b, "grid[1][2]").as_int64(), 6);
  EXPECT_EQ(dec.extract(b.b, "rows[0][1]").as_int64(), 2);
}

TEST(CdrHand, BadPathsNameTheStep) {
  const CdrDecoder dec(registry(), "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_THROW(dec.path("header.stamp"), InvalidArgument);       // a struct, not a value
  EXPECT_THROW(dec.path("header.stamp.secs"), InvalidArgument);  // no such field
  EXPECT_THROW(dec.path("format[0]"), InvalidArgument);          // index into a string
  EXPECT_THROW(dec.path("data"), InvalidArgument);               // a sequence, not a value
  try {
    dec.path("header.stamp.secs");
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("has no field 'secs' (fields: sec, nanosec)"),
              std::string::npos)
        << e.what();
  }
}

TEST(CdrHand, PrintOptionsRefuseZeroLimits) {
  PrintOptions o;
  o.max_elements = 0;
  EXPECT_THROW(o.validate(), InvalidArgument);
  Bytes b;
  b.put<std::uint8_t>(1).pad_to(12).put(1.0);
  EXPECT_THROW(CdrDecoder(small(), "t::A").to_yaml(b.b, o), InvalidArgument);
}

TEST(CdrHand, FieldValueConversionsRefuseWhatDoesNotFit) {
  EXPECT_EQ(FieldValue{std::uint64_t{7}}.as_int64(), 7);
  EXPECT_EQ(FieldValue{std::int64_t{7}}.as_uint64(), 7u);
  EXPECT_THROW(FieldValue{std::int64_t{-1}}.as_uint64(), InvalidArgument);
  EXPECT_THROW(FieldValue{std::uint64_t{1} << 63}.as_int64(), InvalidArgument);
  EXPECT_THROW(FieldValue{std::string("x")}.as_double(), InvalidArgument);
  EXPECT_THROW(FieldValue{1.5}.as_string(), InvalidArgument);
  EXPECT_EQ(FieldValue{true}.as_double(), 1.0);
  EXPECT_EQ(FieldValue{std::string("a\"b")}.str(), "\"a\\\"b\"");
}

TEST(CdrHand, ShortBufferNamesTheHeader) {
  const auto err = CdrDecoder(small(), "t::A").validate(std::vector<std::uint8_t>{0x00, 0x01});
  ASSERT_TRUE(err);
  EXPECT_EQ(err->offset(), 0u);
  EXPECT_NE(err->message().find("shorter than the 4-byte encapsulation header"), std::string::npos);
}

}  // namespace
}  // namespace encircle::introspection
