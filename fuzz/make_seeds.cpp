// Writes the seed corpus of every harness into DIR/<harness>/ from the project's own encoders and
// files: valid inputs of each format, which the fuzzers then mutate. Run by the `fuzz_seeds`
// target; its output is committed in fuzz/corpus/ (so a fuzz run needs no build of this tool)
// and is byte-identical from run to run. Usage: fuzz_make_seeds SOURCE_DIR OUT_DIR
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "encircle/bag/bag_writer.hpp"
#include "encircle/create_base/oi.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/introspection/json.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "encircle/mocap/natnet.hpp"

namespace fs = std::filesystem;
using namespace encircle;
using Bytes = std::vector<std::uint8_t>;

namespace {

fs::path g_out;

void put(const std::string& harness, const std::string& name, const Bytes& b) {
  const fs::path dir = g_out / harness;
  fs::create_directories(dir);
  std::ofstream f(dir / name, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!f) {
    std::fprintf(stderr, "fuzz_make_seeds: cannot write %s\n", (dir / name).c_str());
    std::exit(1);
  }
}
Bytes text(const std::string& s) {
  return Bytes(s.begin(), s.end());
}
Bytes prefixed(std::uint8_t b, Bytes rest) {
  rest.insert(rest.begin(), b);
  return rest;
}
Bytes file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_make_seeds SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path src = argv[1];
  g_out = argv[2];
  const auto reg = introspection::TypeRegistry::from_paths({src / "idl"});
  const auto names = reg.type_names();

  // CDR and JSON: the all-defaults sample of a spread of types (the harness's byte 0 picks the
  // type by index into the sorted names, as here).
  for (std::size_t i = 0; i < names.size(); i += 3) {
    const auto type = reg.at(names[i]);
    const Bytes cdr = introspection::json_to_cdr(*type, nlohmann::json::object());
    put("cdr", "defaults_" + std::to_string(i), prefixed(static_cast<std::uint8_t>(i), cdr));
    const std::string json = introspection::cdr_to_json(*type, cdr).dump();
    put("json_cdr", "defaults_" + std::to_string(i),
        prefixed(static_cast<std::uint8_t>(i), text(json)));
  }

  // IDL: self-contained schemas as recordings carry them.
  for (std::size_t i = 0; i < names.size(); i += 5)
    put("idl", "schema_" + std::to_string(i), text(reg.schema_idl(names[i])));

  // MCAP: a small recording, plain and zstd, and one cut short (no summary).
  for (const auto compression : {bag::Compression::kNone, bag::Compression::kZstd}) {
    if (compression == bag::Compression::kZstd && !bag::zstd_available()) continue;
    const fs::path tmp = g_out / "tmp.mcap";
    {
      bag::BagWriterOptions o;
      o.compression = compression;
      o.chunk_size_bytes = 512;
      bag::BagWriter w(tmp, o);
      const std::string twist = "geometry_msgs::msg::dds_::Twist_";
      const auto ch = w.add_channel("rt/r1/cmd_vel", twist, reg.schema_idl(twist));
      const Bytes sample = introspection::json_to_cdr(*reg.at(twist), nlohmann::json::object());
      for (int k = 0; k < 6; ++k) {
        const Time t = Time::from_ns(std::int64_t{k} * 100'000'000);
        w.write(ch, t, t, sample);
      }
      w.close();
    }
    const Bytes b = file(tmp);
    const std::string tag = compression == bag::Compression::kNone ? "plain" : "zstd";
    put("mcap", tag, b);
    put("mcap", tag + "_cut",
        Bytes(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(b.size() * 2 / 3)));
    fs::remove(tmp);
  }

  // Manifests: the shipped ones.
  for (const char* m : {"sim-two-robots.yaml", "robots-create.yaml", "sim-stereo-nbv-1.yaml"})
    put("manifest", m, file(src / "deployment" / m));

  // Calibration (byte 0 even) and QoS profiles (odd).
  const auto cam = geometry::CameraModel::pinhole(640, 480, 525.0, 525.0, 319.5, 239.5);
  put("yaml_files", "calibration", prefixed(0, text(geometry::calibration_to_yaml(cam))));
  put("yaml_files", "profiles", prefixed(1, file(src / "qos" / "profiles.yaml")));

  // NatNet: SERVERINFO, MODELDEF and a frame of two bodies, per version (byte 0 = version index
  // of the harness: 0 3.0, 1 3.1, 2 4.0, 3 4.1).
  const mocap::natnet::Version versions[] = {
      {3, 0, 0, 0}, {3, 1, 0, 0}, {4, 0, 0, 0}, {4, 1, 0, 0}};
  for (std::uint8_t vi = 0; vi < 4; ++vi) {
    const auto v = versions[vi];
    mocap::natnet::ServerInfo info;
    info.app_name = "Motive";
    info.natnet_version = v;
    put("natnet", "serverinfo_" + v.str(), prefixed(vi, mocap::natnet::encode_server_info(info)));
    std::vector<mocap::natnet::RigidBodyDescription> bodies(2);
    bodies[0].name = "rig";
    bodies[0].id = 1;
    bodies[1].name = "r1";
    bodies[1].id = 2;
    put("natnet", "modeldef_" + v.str(), prefixed(vi, mocap::natnet::encode_model_def(bodies, v)));
    mocap::natnet::FrameOfData frame;
    frame.frame_number = 42;
    for (int k = 0; k < 2; ++k) {
      mocap::natnet::RigidBodySample s;
      s.id = k + 1;
      s.position = {0.5f * static_cast<float>(k), 1.0f, 2.0f};
      s.params = 1;
      frame.rigid_bodies.push_back(s);
    }
    put("natnet", "frame_" + v.str(), prefixed(vi, mocap::natnet::encode_frame(frame, v)));
  }

  // Create: three stream frames back to back, garbage between, per model.
  for (const auto model : {create_base::oi::Model::kCreate1, create_base::oi::Model::kCreate2}) {
    create_base::oi::Sensors s;
    s.voltage_mv = 15000;
    s.charge_mah = 2000;
    s.capacity_mah = 2600;
    s.oi_mode = 2;
    const auto ids = create_base::oi::adapter_stream_ids(model);
    Bytes stream = {static_cast<std::uint8_t>(model == create_base::oi::Model::kCreate1 ? 0 : 1),
                    4};
    for (int k = 0; k < 3; ++k) {
      const Bytes f = create_base::oi::encode_stream_frame(ids, s, model);
      stream.insert(stream.end(), f.begin(), f.end());
      if (k == 0) stream.insert(stream.end(), {0x13, 0x05, 0xff});  // a false header, garbage
    }
    put("create_stream", create_base::oi::to_string(model), stream);
  }
  // CompressedImage: JPEG (baseline, progressive, grey) and PNG (colour, grey) of a small
  // synthetic frame, one whose header claims 65535 x 65535, one cut in half. Byte 0 picks what
  // the receiver expects (0: 64x48, 1: the header's size, 2: up to 256 px), byte 1 the colour.
  {
    cv::Mat img(48, 64, CV_8UC3);
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const bool disc = (x - 32) * (x - 32) + (y - 24) * (y - 24) < 225;
        img.at<cv::Vec3b>(y, x) = disc ? cv::Vec3b(255, 255, 255)
                                       : cv::Vec3b(static_cast<std::uint8_t>(4 * x),
                                                   static_cast<std::uint8_t>(5 * y), 90);
      }
    cv::Mat grey(24, 32, CV_8UC1);
    for (int y = 0; y < grey.rows; ++y)
      for (int x = 0; x < grey.cols; ++x)
        grey.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(8 * x ^ 8 * y);
    auto enc = [](const std::string& ext, const cv::Mat& m, std::vector<int> params) {
      Bytes b;
      if (!cv::imencode(ext, m, b, params)) {
        std::fprintf(stderr, "fuzz_make_seeds: cannot encode %s\n", ext.c_str());
        std::exit(1);
      }
      return b;
    };
    const Bytes jpeg = enc(".jpg", img, {cv::IMWRITE_JPEG_QUALITY, 75});
    put("compressed_image", "jpeg_64x48", prefixed(0, prefixed(0, jpeg)));
    put("compressed_image", "jpeg_64x48_progressive_grey",
        prefixed(2, prefixed(1, enc(".jpg", img, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}))));
    put("compressed_image", "jpeg_32x24_grey", prefixed(1, prefixed(1, enc(".jpg", grey, {}))));
    put("compressed_image", "png_64x48", prefixed(0, prefixed(0, enc(".png", img, {}))));
    put("compressed_image", "png_32x24_grey", prefixed(1, prefixed(0, enc(".png", grey, {}))));
    // The first start-of-frame segment's height and width (bytes 5-8 after its marker).
    Bytes huge = jpeg;
    for (std::size_t i = 2; i + 9 < huge.size(); ++i)
      if (huge[i] == 0xFF && huge[i + 1] == 0xC0) {
        for (std::size_t k = 5; k < 9; ++k) huge[i + k] = 0xFF;
        break;
      }
    put("compressed_image", "jpeg_claims_65535x65535", prefixed(2, prefixed(0, huge)));
    put("compressed_image", "jpeg_cut_in_half",
        prefixed(1, prefixed(0, Bytes(jpeg.begin(),
                                      jpeg.begin() + static_cast<long>(jpeg.size() / 2)))));
  }
  std::printf("fuzz_make_seeds: wrote %s\n", g_out.c_str());
  return 0;
}
