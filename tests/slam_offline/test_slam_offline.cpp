// encircle slam: CoSLAM on an MCAP recording made here from the CoSLAM evaluation's rendered
// sequence (coslam_eval SequenceSimulator: images, true camera poses, pixel labels), recorded with
// the same topics and types the simulation publishes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "encircle/bag/bag_writer.hpp"
#include "encircle/core/check.hpp"
#include "encircle/coslam_eval/evaluation.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "encircle/io/json.hpp"
#include "encircle/slam_offline/slam_offline.hpp"

namespace encircle::slam_offline {
namespace {

namespace fs = std::filesystem;

const introspection::TypeRegistry& registry() {
  static const auto r = introspection::TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  return r;
}

template <dds::DdsType T>
bag::ChannelId channel(bag::BagWriter& w, const std::string& topic) {
  const std::string type = dds::TypeSupport<T>::type_name();
  return w.add_channel(topic, type, registry().schema_idl(type));
}

template <dds::DdsType T>
void write(bag::BagWriter& w, bag::ChannelId c, Time log_time, const dds::Sample<T>& s) {
  const auto cdr = dds::serialize(dds::TypeSupport<T>::descriptor(), &s.get());
  w.write(c, log_time, log_time, cdr);
}

std::vector<std::uint8_t> encode(const cv::Mat& m, const std::string& ext) {
  std::vector<std::uint8_t> out;
  std::vector<int> params;
  if (ext == ".jpg") params = {cv::IMWRITE_JPEG_QUALITY, 90};
  EXPECT_TRUE(cv::imencode(ext, m, out, params));
  return out;
}

/// What goes into a test recording.
struct Spec {
  double duration_s = 5.0;
  bool frame_sets = true;  ///< rt/slam/frame_set; else per-camera compressed images
  bool camera_info = true;
  bool ground_truth = true;
  int frame_truth_every = 5;    ///< labels every N frames (0: none)
  std::vector<int> garbage_r2;  ///< frames whose r2 image bytes are not an image
  Duration r2_stamp_offset{0};  ///< per-camera mode: r2's capture stamps shifted by this
};

/// The CoSLAM evaluation's sequence, shortened: target from 1 s, robots orbit from 2 s, tags
/// removed at 3 s (after the robots moved).
coslam::SequenceOptions sequence(double duration_s) {
  coslam::SequenceOptions s;
  s.duration_s = duration_s;
  s.target_start_s = 1.0;
  s.robots_start_s = 2.0;
  s.tags_removed_s = 3.0;
  s.seed = 3;
  return s;
}

/// Records the sequence into `path`; returns the number of frame sets.
int make_recording(const fs::path& path, const Spec& spec, coslam::CoSlamOptions* configured) {
  coslam::SequenceSimulator sim(sequence(spec.duration_s));
  coslam::CoSlamOptions co;
  sim.configure(co);
  if (configured) *configured = co;
  const std::vector<std::string> names = co.camera_names;
  const std::size_t n = names.size();
  const Eigen::Isometry3d T_camera_base =
      geometry::camera_pose_in_world(geometry::Pose2D{}, geometry::CameraMount{}).inverse();

  bag::BagWriter w(path);
  const bag::ChannelId gt_ch = channel<msg::GroundTruth>(w, "rt/sim/ground_truth");
  const bag::ChannelId set_ch = channel<msg::FrameSet>(w, "rt/slam/frame_set");
  std::vector<bag::ChannelId> info_ch, img_ch, truth_ch;
  for (const auto& r : names) {
    info_ch.push_back(channel<ros_msg::CameraInfo>(w, "rt/" + r + "/camera/camera_info"));
    img_ch.push_back(channel<ros_msg::CompressedImage>(w, "rt/" + r + "/camera/image/compressed"));
    truth_ch.push_back(channel<msg::FrameTruth>(w, "rt/sim/" + r + "/frame_truth"));
  }
  if (spec.camera_info) {
    for (std::size_t i = 0; i < n; ++i) {
      dds::Sample<ros_msg::CameraInfo> info;
      dds::fill_header(info->header, Time{0}, names[i] + "/camera");
      dds::to_camera_info(co.calibrations[i], *info);
      write(w, info_ch[i], Time{0}, info);
    }
  }
  int k = 0;
  std::uint32_t seq = 0;
  while (sim.has_next()) {
    const coslam::SimulatedFrameSet fs = sim.next();
    const Time t = fs.input.stamp;
    if (spec.ground_truth) {
      dds::Sample<msg::GroundTruth> g;
      dds::fill_header(g->header, t, seq, "world");
      auto* robots = dds::resize_sequence(g->robots, static_cast<std::uint32_t>(n));
      for (std::size_t i = 0; i < n; ++i) {
        dds::set_string(robots[i].name, names[i]);
        const Eigen::Isometry3d T_world_base = fs.T_world_camera_true[i] * T_camera_base;
        const Eigen::Vector3d x = T_world_base.linear().col(0);
        robots[i].pose = dds::planar_pose(T_world_base.translation().x(),
                                          T_world_base.translation().y(), std::atan2(x.y(), x.x()));
        robots[i].camera_pose = dds::to_pose(fs.T_world_camera_true[i]);
      }
      g->target_pose = dds::planar_pose(fs.target_xy_m.x(), fs.target_xy_m.y(), 0.0);
      g->target_height_m = sim.target_height_m();
      g->target_radius_m = sim.target_radius_m();
      write(w, gt_ch, t, g);
    }
    std::vector<std::vector<std::uint8_t>> jpeg(n);
    for (std::size_t i = 0; i < n; ++i) {
      jpeg[i] = encode(fs.input.cameras[i].image, ".jpg");
      if (i == 1 &&
          std::find(spec.garbage_r2.begin(), spec.garbage_r2.end(), k) != spec.garbage_r2.end()) {
        jpeg[i].assign(500, 0x5a);  // not an image
      }
    }
    if (spec.frame_truth_every > 0 && k % spec.frame_truth_every == 0) {
      for (std::size_t i = 0; i < n; ++i) {
        dds::Sample<msg::FrameTruth> ft;
        dds::fill_header(ft->header, t, seq, "world");
        dds::set_string(ft->camera, names[i]);
        ft->camera_pose = dds::to_pose(fs.T_world_camera_true[i]);
        const auto png = encode(fs.labels[i], ".png");
        dds::assign_sequence(ft->labels_png, std::span<const std::uint8_t>(png));
        write(w, truth_ch[i], t, ft);
      }
    }
    const Time log = t + std::chrono::milliseconds(1);  // the set leaves sync after its frames
    if (spec.frame_sets) {
      dds::Sample<msg::FrameSet> s;
      dds::fill_header(s->header, t, seq, "world");
      auto* frames = dds::resize_sequence(s->frames, static_cast<std::uint32_t>(n));
      for (std::size_t i = 0; i < n; ++i) {
        dds::set_string(frames[i].camera, names[i]);
        dds::fill_header(frames[i].header, t, names[i] + "/camera");
        dds::set_string(frames[i].format, "jpeg");
        dds::assign_sequence(frames[i].data, std::span<const std::uint8_t>(jpeg[i]));
      }
      write(w, set_ch, log, s);
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const Time stamp = i == 1 ? t + spec.r2_stamp_offset : t;
        dds::Sample<ros_msg::CompressedImage> img;
        dds::fill_header(img->header, stamp, names[i] + "/camera");
        dds::set_string(img->format, "jpeg");
        dds::assign_sequence(img->data, std::span<const std::uint8_t>(jpeg[i]));
        write(w, img_ch[i], std::max(log, stamp), img);
      }
    }
    ++seq;
    ++k;
  }
  w.close();
  return k;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("encircle_slam_offline_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::size_t lines_of(const fs::path& p) {
  std::ifstream f(p);
  std::size_t n = 0;
  std::string line;
  while (std::getline(f, line)) ++n;
  return n;
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// One 5 s recording with ground truth and labels, run once for the whole suite.
class OfflineRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(temp_dir("suite"));
    coslam::CoSlamOptions configured;
    frames_ = make_recording(*dir_ / "rec.mcap", Spec{}, &configured);
    markers_ = new std::vector<coslam::KnownMarker>(configured.init.markers);
    OfflineSlamOptions o = options(*dir_ / "rec.mcap", *dir_ / "out");
    result_ = new OfflineSlamResult(run_slam_offline(o));
  }
  static void TearDownTestSuite() {
    if (std::getenv("ENCIRCLE_KEEP_TEST_OUTPUT") == nullptr) fs::remove_all(*dir_);
    delete result_;
    delete markers_;
    delete dir_;
  }
  static OfflineSlamOptions options(const fs::path& rec, const fs::path& out) {
    OfflineSlamOptions o;
    o.recording = rec;
    o.out_dir = out;
    o.slam.init.markers = *markers_;  // the rendered scene's tags
    return o;
  }
  static fs::path* dir_;
  static int frames_;
  static std::vector<coslam::KnownMarker>* markers_;
  static OfflineSlamResult* result_;
};
fs::path* OfflineRun::dir_ = nullptr;
int OfflineRun::frames_ = 0;
std::vector<coslam::KnownMarker>* OfflineRun::markers_ = nullptr;
OfflineSlamResult* OfflineRun::result_ = nullptr;

TEST_F(OfflineRun, ProcessesEveryFrameSetAndWritesEveryOutput) {
  const OfflineSlamResult& r = *result_;
  std::cout << r.summary_text();
  EXPECT_EQ(r.frames, static_cast<std::uint64_t>(frames_));  // 5 s at 30 Hz = 150
  EXPECT_EQ(frames_, 150);
  EXPECT_TRUE(r.initialized) << r.init_failure;
  EXPECT_EQ(r.init_time_s, 0.0);  // the first set initialises (tags and all cameras in view)
  EXPECT_TRUE(r.damage.empty());
  EXPECT_TRUE(r.warnings.empty()) << r.summary_text();
  for (const char* f :
       {"poses.csv", "dynamic_points.csv", "map_points.csv", "evaluation.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(*dir_ / "out" / f)) << f;
  }
  EXPECT_EQ(lines_of(*dir_ / "out" / "poses.csv"), 1u + 2u * 150u);  // header + per set per camera
  EXPECT_EQ(lines_of(*dir_ / "out" / "evaluation.csv"), 1u + 150u);
  EXPECT_GT(lines_of(*dir_ / "out" / "map_points.csv"), 100u);
  EXPECT_GT(lines_of(*dir_ / "out" / "dynamic_points.csv"), 100u);
  // summary.json is JSON (parsed, not searched) with the result's figures under their keys.
  const encircle::io::Json json = encircle::io::read_json_file(*dir_ / "out" / "summary.json");
  for (const char* key :
       {"slam_ate_m", "slam_scale_error_max", "dynamic_precision", "dynamic_precision_labels",
        "dynamic_recall", "dynamic_recall_labels", "target_static_share", "init_time_s",
        "median_ms", "p99_ms", "per_robot"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_EQ(json.at("format"), "encircle.slam_offline.summary/1");
  EXPECT_EQ(json.at("frames"), 150);
  EXPECT_EQ(json.at("initialized"), r.initialized);
  EXPECT_DOUBLE_EQ(json.at("slam_ate_m").get<double>(), r.slam_ate_m);
  EXPECT_DOUBLE_EQ(json.at("dynamic_precision").get<double>(), r.dynamic_precision);
  EXPECT_DOUBLE_EQ(json.at("median_ms").get<double>(), r.median_ms);
  ASSERT_EQ(json.at("per_robot").size(), r.per_robot.size());
  for (const auto& robot : r.per_robot) {
    EXPECT_DOUBLE_EQ(json.at("per_robot").at(robot.name).at("slam_ate_m").get<double>(),
                     robot.ate_m)
        << robot.name;
  }
}

// Bounds: measured on this recording (2-vCPU EPYC, Release): base ATE 0.003 / 0.004 m, camera
// centres 0.004 / 0.004 m, max |scale ratio − 1| 0.012; 3D precision 0.79, recall 0.997, left
// static 0.003; by labels precision 0.77, recall 0.92, left static 0.025. The margins (≈ 4× on
// the errors, 0.1–0.2 on the shares) leave room for back-end changes that keep it sound.
constexpr double kMaxAteM = 0.015;
constexpr double kMaxScaleError = 0.03;

TEST_F(OfflineRun, TrajectoryErrorAndScaleWithinMeasuredBounds) {
  const OfflineSlamResult& r = *result_;
  ASSERT_TRUE(r.has_ground_truth);
  ASSERT_EQ(r.per_robot.size(), 2u);
  for (const auto& rr : r.per_robot) {
    EXPECT_EQ(rr.poses, 150.0) << rr.name;  // every pose compared with truth
    EXPECT_EQ(rr.lost_frames, 0u) << rr.name;
    EXPECT_LT(rr.ate_m, kMaxAteM) << rr.name;
    EXPECT_LT(rr.camera_ate_m, kMaxAteM) << rr.name;
    EXPECT_GE(rr.max_position_error_m, rr.ate_m) << rr.name;  // RMS ≤ max
  }
  EXPECT_LT(r.slam_ate_m, kMaxAteM);
  EXPECT_LT(r.slam_scale_error_max, kMaxScaleError);
  EXPECT_NEAR(r.slam_scale_ratio_final, 1.0, kMaxScaleError);
}

TEST_F(OfflineRun, DynamicPointsWithinMeasuredBounds) {
  const OfflineSlamResult& r = *result_;
  EXPECT_GT(r.dynamic_points_per_frame, 20.0);  // measured 131 before the motion check
  // 3-D precision measured 0.789 before CoSLAM's motion check of dynamic points (the false
  // dynamic points near the target's edges, issue 15), 0.966 with it. Below 0.90 the check has
  // stopped working; above 0.995 on this recording the measure has changed (e.g. false points no
  // longer counted), not the SLAM improved: re-measure and restate the bound. (It was `<= 1.0`,
  // the measure's own limit, which cannot fail.)
  EXPECT_GT(r.dynamic_precision, 0.90);
  EXPECT_LT(r.dynamic_precision, 0.995);
  EXPECT_GT(r.dynamic_recall, 0.85);
  EXPECT_LT(r.target_static_share, 0.15);
  ASSERT_TRUE(r.has_frame_truth);
  EXPECT_EQ(r.label_frames, 23u);  // every 5th frame while the target moves (1.03 s .. 4.97 s)
  EXPECT_GT(r.dynamic_precision_labels, 0.65);
  EXPECT_GT(r.dynamic_recall_labels, 0.8);
  EXPECT_LT(r.target_static_share_labels, 0.1);
}

TEST_F(OfflineRun, TruncatedRecordingProcessesTheReadablePartAndReportsTheDamage) {
  const fs::path cut = *dir_ / "cut.mcap";
  const auto size = fs::file_size(*dir_ / "rec.mcap");
  fs::copy_file(*dir_ / "rec.mcap", cut, fs::copy_options::overwrite_existing);
  fs::resize_file(cut, size * 6 / 10);
  const OfflineSlamResult r = run_slam_offline(options(cut, *dir_ / "cut_out"));
  std::cout << r.summary_text();
  EXPECT_FALSE(r.damage.empty());
  EXPECT_GT(r.frames, 30u);
  EXPECT_LT(r.frames, static_cast<std::uint64_t>(frames_));
  EXPECT_TRUE(r.initialized);
  EXPECT_TRUE(fs::exists(*dir_ / "cut_out" / "summary.json"));
  const encircle::io::Json cut_summary =
      encircle::io::read_json_file(*dir_ / "cut_out" / "summary.json");
  ASSERT_EQ(cut_summary.at("damage").size(), r.damage.size());
  EXPECT_EQ(cut_summary.at("damage").at(0).get<std::string>().rfind("offset ", 0), 0u)
      << cut_summary.dump();
  EXPECT_NE(r.summary_text().find("damage: offset"), std::string::npos);
}

TEST(OfflineInputs, DefaultTagRowsAreTheRenderedScenesTags) {
  // `encircle slam` without a markers file uses geometry::default_ar_tags(): the tags sim_camera
  // draws.
  coslam::SequenceSimulator sim(sequence(1.0));
  coslam::CoSlamOptions co;
  sim.configure(co);
  const auto tags = geometry::ar_tags_from_rows({});
  ASSERT_EQ(co.init.markers.size(), tags.size());
  for (std::size_t i = 0; i < tags.size(); ++i) {
    EXPECT_EQ(co.init.markers[i].id, tags[i].id);
    const auto corners = geometry::ar_tag_corners_in_world(tags[i]);
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((co.init.markers[i].corners_world[static_cast<std::size_t>(k)] -
                 corners[static_cast<std::size_t>(k)])
                    .norm(),
                1e-12);
    }
  }
}

TEST(OfflineInputs, MarkerRowsFileIsParsedAndErrorsNameTheLine) {
  const fs::path d = temp_dir("markers");
  std::ofstream(d / "tags.txt") << "# id x y h yaw side\n"
                                   "0, 0.55, 0.50, 0.30, -90, 0.2\n"
                                   "\n"
                                   "1 0.95 0.70 0.65 -90 0.2  # second\n";
  const auto rows = read_marker_rows(d / "tags.txt");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1], (std::vector<double>{1, 0.95, 0.70, 0.65, -90, 0.2}));
  std::ofstream(d / "bad.txt") << "0 0.55 0.50 0.30 -90 0.2\n1 0.95 0.70\n";
  try {
    read_marker_rows(d / "bad.txt");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt':2: expected 6 numbers"), std::string::npos)
        << e.what();
  }
  std::ofstream(d / "word.txt") << "0 0.55 x 0.30 -90 0.2\n";
  EXPECT_THROW(read_marker_rows(d / "word.txt"), InvalidArgument);
  EXPECT_THROW(read_marker_rows(d / "none.txt"), InvalidArgument);
  fs::remove_all(d);
}

TEST(OfflineInputs, SameRecordingGivesTheSameOutput) {
  const fs::path d = temp_dir("determinism");
  Spec spec;
  spec.duration_s = 1.0;
  coslam::CoSlamOptions configured;
  make_recording(d / "rec.mcap", spec, &configured);
  for (const char* out : {"a", "b"}) {
    OfflineSlamOptions o;
    o.recording = d / "rec.mcap";
    o.out_dir = d / out;
    o.slam.init.markers = configured.init.markers;
    run_slam_offline(o);
  }
  for (const char* f : {"poses.csv", "dynamic_points.csv", "map_points.csv"}) {
    EXPECT_EQ(read_text(d / "a" / f), read_text(d / "b" / f)) << f;
  }
  fs::remove_all(d);
}

TEST(OfflineErrors, MissingRecordingIsNamed) {
  OfflineSlamOptions o;
  o.recording = "/nonexistent/run.mcap";
  o.out_dir = temp_dir("missing");
  try {
    run_slam_offline(o);
    FAIL() << "expected OfflineError";
  } catch (const OfflineError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/run.mcap': no such file"), std::string::npos)
        << e.what();
  }
  fs::remove_all(o.out_dir);
}

TEST(OfflineErrors, NotAnMcapFileIsNamed) {
  const fs::path d = temp_dir("notmcap");
  std::ofstream(d / "x.mcap") << "this is not a recording\n";
  OfflineSlamOptions o;
  o.recording = d / "x.mcap";
  o.out_dir = d / "out";
  try {
    run_slam_offline(o);
    FAIL() << "expected OfflineError";
  } catch (const OfflineError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read as MCAP"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(OfflineErrors, RecordingWithoutFramesNamesTheMissingTopics) {
  const fs::path d = temp_dir("noframes");
  {
    bag::BagWriter w(d / "gt.mcap");
    const auto c = channel<msg::GroundTruth>(w, "rt/sim/ground_truth");
    dds::Sample<msg::GroundTruth> g;
    write(w, c, Time{0}, g);
    w.close();
  }
  OfflineSlamOptions o;
  o.recording = d / "gt.mcap";
  o.out_dir = d / "out";
  try {
    run_slam_offline(o);
    FAIL() << "expected OfflineError";
  } catch (const OfflineError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("neither rt/slam/frame_set nor any rt/<camera>/camera/image/compressed"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("topics: rt/sim/ground_truth"), std::string::npos) << what;
  }
  fs::remove_all(d);
}

TEST(OfflineErrors, InvalidOptionsNameTheField) {
  OfflineSlamOptions o;
  o.recording = "x.mcap";
  o.out_dir = "out";
  o.sync_tolerance_s = 0.0;
  o.markers = {{1, 2, 3}};
  try {
    o.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("sync_tolerance_s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("markers"), std::string::npos) << e.what();
  }
}

TEST(OfflineInputs, UndecodableImagesAreCountedAndTheRunGoesOn) {
  // 1 s; r2's image of frames 10, 11 and 12 is garbage: r2 is missing from those sets.
  const fs::path d = temp_dir("garbage");
  Spec spec;
  spec.duration_s = 1.0;
  spec.garbage_r2 = {10, 11, 12};
  coslam::CoSlamOptions configured;
  const int frames = make_recording(d / "rec.mcap", spec, &configured);
  OfflineSlamOptions o;
  o.recording = d / "rec.mcap";
  o.out_dir = d / "out";
  o.slam.init.markers = configured.init.markers;
  const OfflineSlamResult r = run_slam_offline(o);
  EXPECT_EQ(r.frames, static_cast<std::uint64_t>(frames));
  EXPECT_EQ(r.undecodable_images, 3u);
  EXPECT_TRUE(r.initialized);
  bool warned = false;
  for (const auto& w : r.warnings)
    warned = warned || w.find("3 images did not decode") != std::string::npos;
  EXPECT_TRUE(warned) << r.summary_text();
  fs::remove_all(d);
}

TEST(OfflineInputs, PerCameraImagesAreSynchronisedAndMissingCalibrationsDefault) {
  // No frame sets and no camera_info: per-camera images, r2 stamped 5 ms after r1 (within the
  // 20 ms tolerance); the default calibration is the simulation's (640x480, f = 643).
  const fs::path d = temp_dir("percamera");
  Spec spec;
  spec.duration_s = 1.5;
  spec.frame_sets = false;
  spec.camera_info = false;
  spec.ground_truth = false;
  spec.frame_truth_every = 0;
  spec.r2_stamp_offset = std::chrono::milliseconds(5);
  coslam::CoSlamOptions configured;
  const int frames = make_recording(d / "rec.mcap", spec, &configured);
  OfflineSlamOptions o;
  o.recording = d / "rec.mcap";
  o.out_dir = d / "out";
  o.slam.init.markers = configured.init.markers;
  const OfflineSlamResult r = run_slam_offline(o);
  EXPECT_EQ(r.cameras, (std::vector<std::string>{"r1", "r2"}));
  EXPECT_EQ(r.frames, static_cast<std::uint64_t>(frames));
  EXPECT_TRUE(r.initialized);
  EXPECT_FALSE(r.has_ground_truth);
  EXPECT_TRUE(std::isnan(r.slam_ate_m));
  int defaults = 0;
  for (const auto& w : r.warnings)
    defaults += w.find("default calibration 640x480") != std::string::npos;
  EXPECT_EQ(defaults, 2);
  EXPECT_FALSE(fs::exists(d / "out" / "evaluation.csv"));
  EXPECT_TRUE(fs::exists(d / "out" / "summary.json"));
  fs::remove_all(d);
}

TEST(OfflineInputs, ProgressIsReportedAndCanStopTheRun) {
  const fs::path d = temp_dir("progress");
  Spec spec;
  spec.duration_s = 1.0;
  spec.frame_truth_every = 0;
  coslam::CoSlamOptions configured;
  make_recording(d / "rec.mcap", spec, &configured);
  OfflineSlamOptions o;
  o.recording = d / "rec.mcap";
  o.out_dir = d / "out";
  o.slam.init.markers = configured.init.markers;
  std::uint64_t calls = 0, total = 0;
  const OfflineSlamResult r = run_slam_offline(o, [&](const OfflineProgress& p) {
    ++calls;
    total = p.frames_total;
    return p.frames_done < 10;
  });
  EXPECT_EQ(total, 30u);
  EXPECT_EQ(calls, 10u);
  EXPECT_EQ(r.frames, 10u);
  EXPECT_TRUE(r.stopped_early);
  fs::remove_all(d);
}

}  // namespace
}  // namespace encircle::slam_offline
