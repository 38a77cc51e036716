// bench_bag: what the recorder costs. Baseline: the imaging pipeline's load on `encircle record`,
// 4 robots x 30 Hz x ~50 KB JPEG = 6 MB/s and 120 samples/s; a recorder that sustains many times
// that on one core leaves the rest of the machine to the system. Prints figures, asserts nothing.
//
// Google Benchmark (wall time: the writer and reader do file I/O, page cache warm):
//   BM_Write/<compression>         2000 CompressedImage samples of 50 KB written to one file;
//                                  bytes_per_second, x_baseline (multiples of 6 MB/s), file_MB
//   BM_Read/<compression>          the same file read back in log-time order
//   BM_OpenInfo/<compression>      open with the summary and compute info()
//   BM_RecoveryScan/<compression>  open a file cut at 90 % (no summary: linear scan) and info()
//   BM_CdrExtract, BM_CdrValidate, BM_CdrToYaml: CdrDecoder per 50 KB sample (what the recorder
//                                  pays to read header.stamp); budget_share = the share of one
//                                  core at 120 samples/s
// <compression>: 0 = none, 1 = zstd (level 1; skipped when libzstd is not built in).
// Run: bench_bag [--benchmark_repetitions=5] [DIR]   (DIR: where the files go; default the
// system's temporary directory)
#include <benchmark/benchmark.h>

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

namespace fs = std::filesystem;
using namespace encircle;

constexpr double kBaselineBytesPerS = 4 * 30 * 50e3;  // 6 MB/s
constexpr double kBaselineSamplesPerS = 4 * 30;       // 120 samples/s
constexpr int kFrames = 2000;
constexpr std::size_t kFrameBytes = 50'000;
const std::string kType = "sensor_msgs::msg::dds_::CompressedImage_";

fs::path& directory() {
  static fs::path dir = fs::temp_directory_path();
  return dir;
}

const introspection::TypeRegistry& registry() {
  static const auto reg = introspection::TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  return reg;
}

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

/// 64 distinct samples, cycled through.
const std::vector<std::vector<std::uint8_t>>& frames() {
  static const auto f = [] {
    std::mt19937 rng(1);
    std::vector<std::vector<std::uint8_t>> out;
    for (int i = 0; i < 64; ++i)
      out.push_back(image_sample(static_cast<std::uint32_t>(i), kFrameBytes, rng));
    return out;
  }();
  return f;
}

double sample_bytes() {
  return static_cast<double>(kFrames) * static_cast<double>(frames()[0].size());
}

bag::Compression compression_of(const benchmark::State& state) {
  return state.range(0) == 0 ? bag::Compression::kNone : bag::Compression::kZstd;
}

/// Writes the kFrames samples to `file`.
void write_bag(const fs::path& file, bag::Compression compression) {
  bag::BagWriterOptions o;
  o.compression = compression;
  bag::BagWriter w(file, o);
  const auto ch =
      w.add_channel("rt/r1/camera/image/compressed", kType, registry().schema_idl(kType));
  for (int i = 0; i < kFrames; ++i) {
    const Time t = Time::from_ns(std::int64_t{i} * 33'333'333);
    w.write(ch, t, t, frames()[static_cast<std::size_t>(i) % frames().size()]);
  }
  w.close();
}

/// The file of a configuration, written once (read, open and recovery benchmarks).
fs::path bag_file(bag::Compression compression) {
  const fs::path file =
      directory() / ("bench_bag_" + std::string(bag::compression_name(compression)) + ".mcap");
  if (!fs::exists(file)) write_bag(file, compression);
  return file;
}

/// That file cut just before its 90 % mark (no Data End, no summary).
fs::path cut_file(bag::Compression compression) {
  const fs::path file = bag_file(compression);
  const fs::path cut =
      directory() / ("bench_bag_" + std::string(bag::compression_name(compression)) + "_cut.mcap");
  if (!fs::exists(cut)) {
    const auto size = fs::file_size(file);
    std::ifstream in(file, std::ios::binary);
    std::vector<char> bytes(size);
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    std::ofstream(cut, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(size * 9 / 10));
  }
  return cut;
}

bool skip_unavailable(benchmark::State& state) {
  if (compression_of(state) == bag::Compression::kZstd && !bag::zstd_available()) {
    state.SkipWithError("zstd is not built in");
    return true;
  }
  return false;
}

void BM_Write(benchmark::State& state) {
  if (skip_unavailable(state)) return;
  const auto compression = compression_of(state);
  const fs::path file = directory() / "bench_bag_write.mcap";
  for (auto _ : state) write_bag(file, compression);
  const double runs = static_cast<double>(state.iterations());
  state.SetBytesProcessed(static_cast<std::int64_t>(runs * sample_bytes()));
  state.counters["x_baseline"] =
      benchmark::Counter(runs * sample_bytes() / kBaselineBytesPerS, benchmark::Counter::kIsRate);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(file)) / 1e6;
  state.counters["samples_MB"] = sample_bytes() / 1e6;
  fs::remove(file);
  state.SetLabel(std::string(bag::compression_name(compression)));
}
BENCHMARK(BM_Write)->ArgName("zstd")->Arg(0)->Arg(1)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Read(benchmark::State& state) {
  if (skip_unavailable(state)) return;
  const fs::path file = bag_file(compression_of(state));
  std::size_t n = 0;
  for (auto _ : state) {
    n = 0;
    bag::BagReader r(file);
    auto c = r.messages();
    while (c.next()) ++n;
  }
  state.SetBytesProcessed(
      static_cast<std::int64_t>(static_cast<double>(state.iterations()) * sample_bytes()));
  state.counters["msgs"] = static_cast<double>(n);
  state.SetLabel(std::string(bag::compression_name(compression_of(state))));
}
BENCHMARK(BM_Read)->ArgName("zstd")->Arg(0)->Arg(1)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_OpenInfo(benchmark::State& state) {
  if (skip_unavailable(state)) return;
  const fs::path file = bag_file(compression_of(state));
  for (auto _ : state) {
    bag::BagReader r(file);
    benchmark::DoNotOptimize(r.info().message_count);
  }
  state.SetLabel(std::string(bag::compression_name(compression_of(state))) + ", with summary");
}
BENCHMARK(BM_OpenInfo)
    ->ArgName("zstd")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_RecoveryScan(benchmark::State& state) {
  if (skip_unavailable(state)) return;
  const fs::path file = cut_file(compression_of(state));
  std::size_t recovered = 0;
  for (auto _ : state) {
    bag::BagReader r(file);
    recovered = r.info().message_count;
  }
  state.counters["recovered_msgs"] = static_cast<double>(recovered);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(file)) / 1e6;
  state.SetLabel(std::string(bag::compression_name(compression_of(state))) + ", cut at 90 %");
}
BENCHMARK(BM_RecoveryScan)
    ->ArgName("zstd")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

/// CPU time per sample, and the share of one core that costs at 120 samples/s.
void per_sample_counters(benchmark::State& state) {
  state.counters["budget_share"] =
      benchmark::Counter(static_cast<double>(state.iterations()) / kBaselineSamplesPerS,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

const introspection::CdrDecoder& decoder() {
  static const introspection::CdrDecoder dec(registry(), kType);
  return dec;
}

void BM_CdrExtract(benchmark::State& state) {
  const auto path = decoder().path("header.stamp.nanosec");
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(decoder().extract(frames()[i++ % frames().size()], path).as_uint64());
  }
  per_sample_counters(state);
  state.SetLabel("header.stamp.nanosec of a 50 KB image");
}
BENCHMARK(BM_CdrExtract)->Unit(benchmark::kMicrosecond);

void BM_CdrValidate(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(decoder().decoded_size(frames()[i++ % frames().size()]));
  }
  per_sample_counters(state);
  state.SetLabel("decoded_size of a 50 KB image");
}
BENCHMARK(BM_CdrValidate)->Unit(benchmark::kMicrosecond);

void BM_CdrToYaml(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(decoder().to_yaml(frames()[i++ % frames().size()]).size());
  }
  per_sample_counters(state);
  state.SetLabel("a 50 KB image");
}
BENCHMARK(BM_CdrToYaml)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (argc > 2) {
    std::fprintf(stderr, "usage: bench_bag [benchmark flags] [DIR]\n");
    return 2;
  }
  if (argc == 2) directory() = argv[1];
  std::printf(
      "bench_bag: %d CompressedImage samples of %zu B in %s; baseline load %.1f MB/s, %.0f "
      "samples/s (4 robots x 30 Hz x 50 KB)\n",
      kFrames, frames()[0].size(), directory().string().c_str(), kBaselineBytesPerS / 1e6,
      kBaselineSamplesPerS);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto c : {bag::Compression::kNone, bag::Compression::kZstd}) {
    const std::string name = std::string(bag::compression_name(c));
    std::error_code ec;
    fs::remove(directory() / ("bench_bag_" + name + ".mcap"), ec);
    fs::remove(directory() / ("bench_bag_" + name + "_cut.mcap"), ec);
  }
  return 0;
}
