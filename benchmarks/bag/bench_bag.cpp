// bench_bag: what the recorder costs. Baseline: the imaging pipeline's load on `encircle record`,
// 4 robots x 30 Hz x ~50 KB JPEG = 6 MB/s and 120 samples/s; a recorder that sustains many times
// that on one core leaves the rest of the machine to the system. Prints figures, asserts nothing.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/bag/bag_writer.hpp"
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/type_registry.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr double kBaselineMBps = 4 * 30 * 50e3 / 1e6;  // 6 MB/s
constexpr int kFrames = 2000;
constexpr std::size_t kFrameBytes = 50'000;

/// A CompressedImage_ sample (CDR_LE) with `n` random (incompressible, like JPEG) bytes.
std::vector<std::uint8_t> image_sample(std::uint32_t seq, std::size_t n, std::mt19937& rng) {
  std::vector<std::uint8_t> b = {0x00, 0x01, 0x00, 0x00};
  auto u32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  u32(seq / 30);                  // header.stamp.sec
  u32((seq % 30) * 33'333'333u);  // header.stamp.nanosec
  u32(10);                        // header.frame_id
  for (char c : std::string("r1/camera")) b.push_back(static_cast<std::uint8_t>(c));
  b.push_back(0);
  while (b.size() % 4) b.push_back(0);
  u32(5);  // format
  for (char c : std::string("jpeg")) b.push_back(static_cast<std::uint8_t>(c));
  b.push_back(0);
  while ((b.size() - 4) % 4) b.push_back(0);
  u32(static_cast<std::uint32_t>(n));  // data
  for (std::size_t i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(rng()));
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  using namespace encircle;
  const fs::path dir = argc > 1 ? fs::path(argv[1]) : fs::temp_directory_path();
  const auto reg = introspection::TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  const std::string type = "sensor_msgs::msg::dds_::CompressedImage_";
  std::mt19937 rng(1);
  std::vector<std::vector<std::uint8_t>> frames;
  for (int i = 0; i < 64; ++i)
    frames.push_back(image_sample(static_cast<std::uint32_t>(i), kFrameBytes, rng));
  std::printf(
      "bench_bag: %d CompressedImage samples of %zu B; baseline load %.1f MB/s (4 robots x 30 Hz x "
      "50 KB)\n",
      kFrames, frames[0].size(), kBaselineMBps);

  for (const auto compression : {bag::Compression::kNone, bag::Compression::kZstd}) {
    if (compression == bag::Compression::kZstd && !bag::zstd_available()) continue;
    const fs::path file = dir / "bench_bag.mcap";
    bag::BagWriterOptions o;
    o.compression = compression;
    double write_s = 0;
    {
      const auto t0 = Clock::now();
      bag::BagWriter w(file, o);
      const auto ch = w.add_channel("rt/r1/camera/image/compressed", type, reg.schema_idl(type));
      for (int i = 0; i < kFrames; ++i) {
        const Time t = Time::from_ns(std::int64_t{i} * 33'333'333);
        w.write(ch, t, t, frames[static_cast<std::size_t>(i) % frames.size()]);
      }
      w.close();
      write_s = seconds_since(t0);
    }
    const double mb = static_cast<double>(kFrames) * static_cast<double>(frames[0].size()) / 1e6;
    const auto t1 = Clock::now();
    std::size_t n = 0;
    {
      bag::BagReader r(file);
      auto c = r.messages();
      while (c.next()) ++n;
    }
    const double read_s = seconds_since(t1);
    // Linear-scan open (no summary): the file cut just before its Data End record.
    const auto size = fs::file_size(file);
    {
      std::ifstream in(file, std::ios::binary);
      std::vector<char> bytes(size);
      in.read(bytes.data(), static_cast<std::streamsize>(size));
      std::ofstream(dir / "bench_bag_cut.mcap", std::ios::binary)
          .write(bytes.data(), static_cast<std::streamsize>(size * 9 / 10));
    }
    const auto t2 = Clock::now();
    std::size_t recovered = 0;
    {
      bag::BagReader r(dir / "bench_bag_cut.mcap");
      recovered = r.info().message_count;
    }
    const double scan_s = seconds_since(t2);
    const auto t3 = Clock::now();
    {
      bag::BagReader r(file);
      (void)r.info();
    }
    const double open_s = seconds_since(t3);
    std::printf(
        "  %-4s write %7.1f MB/s (%5.1fx baseline), file %.1f MB for %.1f MB of samples; read "
        "%7.1f MB/s (%zu msgs)\n",
        std::string(bag::compression_name(compression)).c_str(), mb / write_s,
        mb / write_s / kBaselineMBps, static_cast<double>(size) / 1e6, mb, mb / read_s, n);
    std::printf(
        "       open+info with summary %.2f ms; recovery scan of a cut file %.1f ms (%zu msgs "
        "recovered)\n",
        open_s * 1e3, scan_s * 1e3, recovered);
    fs::remove(file);
    fs::remove(dir / "bench_bag_cut.mcap");
  }

  // Introspection per sample: what the recorder pays to read header.stamp for loss / age metrics.
  const introspection::CdrDecoder dec(reg, type);
  const auto path = dec.path("header.stamp.nanosec");
  constexpr int kReps = 200'000;
  auto t0 = Clock::now();
  std::uint64_t sum = 0;
  for (int i = 0; i < kReps; ++i)
    sum += dec.extract(frames[static_cast<std::size_t>(i) % frames.size()], path).as_uint64();
  const double extract_us = seconds_since(t0) / kReps * 1e6;
  t0 = Clock::now();
  std::size_t bytes = 0;
  for (int i = 0; i < kReps; ++i)
    bytes += dec.decoded_size(frames[static_cast<std::size_t>(i) % frames.size()]);
  const double validate_us = seconds_since(t0) / kReps * 1e6;
  t0 = Clock::now();
  for (int i = 0; i < 20'000; ++i)
    bytes += dec.to_yaml(frames[static_cast<std::size_t>(i) % frames.size()]).size();
  const double yaml_us = seconds_since(t0) / 20'000 * 1e6;
  std::printf(
      "  CdrDecoder on a 50 KB image: extract header.stamp.nanosec %.3f us, validate %.3f us, "
      "to_yaml %.2f us"
      " (budget at 120 samples/s: 8333 us) [%llu %zu]\n",
      extract_us, validate_us, yaml_us, static_cast<unsigned long long>(sum % 10), bytes % 10);
  return 0;
}
