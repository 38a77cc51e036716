// The same recorded run through CoSLAM's input paths (issue 16, distributed CoSLAM): a recording
// of a distributed run (`encircle record`: the robots' images, camera_info, rt/sim/ground_truth
// and rt/slam/track_set) replayed offline, open loop, with the back-end as the coslam component
// builds it (synchronous BA, camera_height scale signal, the default tags):
//   images    the images tracked at the base (CoSlam::process: the centralised layout);
//   recorded  the track sets the base received in the run (rt/slam/track_set: process_tracked);
//   robots    the images through one FeatureTracker per camera, packed and unpacked as the
//             robots' feature_tracker does (positions at 1/64 px, descriptors of births and
//             re-checks, AR tags until initialised): what `recorded` should equal;
//   fresh-K   as robots, plus each track's descriptor computed on the current image every K
//             frames (phase-shifted by track id; K = 1: every track every frame).
// Per camera it prints the camera-centre error in the floor plane against the ground truth at
// the set's stamp: RMS and max from --from on, and the first time it exceeds 0.1 m; with
// --residuals CAM, per 0.1 s the median reprojection error of CAM's linked static / uncertain
// points at the estimated and at the true pose (the truth mapped into the map's frame by the
// offset between the two 0.3 s before --from, when the robots stand still), each bundle
// adjustment applied with CAM's error after it, and the parallax check: over the last 30
// frames, the share of CAM's tracks a pure rotation explains to 1 px (RANSAC) beside how far
// the estimate and the truth moved. Figures, not a test: docs/results.md ("Distributed
// CoSLAM", three robots).
// Usage: bench_trackset_replay REC.mcap [--cameras r1 r2 r3] [--until S] [--from S]
//        [--paths images,recorded,robots,fresh-1,fresh-5] [--residuals r1] [--no-ba]
//        [--set NAME=VALUE ...]
// (--no-ba: without the windowed bundle adjustment of key frames; --set: one of the
// back-end options listed in set_option(), e.g. --set key_frames.translation_m=0.05.)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/decode_sample.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/feature_tracker/brief.hpp"
#include "encircle/feature_tracker/marker_corners.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/io/image_decode.hpp"

namespace {

using namespace encircle;
using namespace encircle::coslam;

struct Args {
  std::string recording;
  std::vector<std::string> cameras{"r1", "r2", "r3"};
  double until_s = 1e9;
  double from_s = 0.0;
  std::vector<std::string> paths{"images", "recorded", "robots", "fresh-1"};
  std::string residuals;
  bool bundle_adjust = true;
  std::vector<std::pair<std::string, double>> sets;  // --set NAME=VALUE, in order
};

[[noreturn]] void usage_error(const std::string& what) {
  std::fprintf(stderr,
               "bench_trackset_replay: %s\nusage: bench_trackset_replay REC.mcap [--cameras r1 r2 "
               "r3] [--until S] [--from S] [--paths images,recorded,robots,fresh-K] "
               "[--residuals CAM] [--no-ba] [--set NAME=VALUE]\n",
               what.c_str());
  std::exit(2);
}

double number(const std::string& flag, const char* v) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end != '\0' || !std::isfinite(x))
    usage_error(flag + ": '" + v + "' is not a number");
  return x;
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage_error(f + " needs a value");
      return argv[++i];
    };
    if (f == "--cameras") {
      a.cameras.clear();
      while (i + 1 < argc && argv[i + 1][0] != '-') a.cameras.emplace_back(argv[++i]);
      if (a.cameras.size() < 2) usage_error("--cameras needs at least two names");
    } else if (f == "--until") {
      a.until_s = number(f, value());
    } else if (f == "--from") {
      a.from_s = number(f, value());
    } else if (f == "--paths") {
      a.paths.clear();
      std::stringstream ss(value());
      for (std::string p; std::getline(ss, p, ',');) a.paths.push_back(p);
    } else if (f == "--no-ba") {
      a.bundle_adjust = false;
    } else if (f == "--set") {
      const std::string kv = value();
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) usage_error("--set: '" + kv + "' is not NAME=VALUE");
      a.sets.emplace_back(kv.substr(0, eq),
                          number("--set " + kv.substr(0, eq), kv.c_str() + eq + 1));
    } else if (f == "--residuals") {
      a.residuals = value();
    } else if (!f.empty() && f[0] == '-') {
      usage_error("unknown option " + f);
    } else if (a.recording.empty()) {
      a.recording = f;
    } else {
      usage_error("one recording only, got '" + a.recording + "' and '" + f + "'");
    }
  }
  if (a.recording.empty()) usage_error("no recording given");
  for (const auto& p : a.paths) {
    const bool fresh = p.rfind("fresh-", 0) == 0 && std::atoi(p.c_str() + 6) >= 1;
    if (p != "images" && p != "recorded" && p != "robots" && !fresh)
      usage_error("--paths: '" + p + "' is not images, recorded, robots or fresh-K (K >= 1)");
  }
  if (!a.residuals.empty() &&
      std::find(a.cameras.begin(), a.cameras.end(), a.residuals) == a.cameras.end())
    usage_error("--residuals: '" + a.residuals + "' is not one of --cameras");
  return a;
}

/// What the replay needs of the recording, read once.
struct Recording {
  std::vector<geometry::CameraModel> calibrations;
  std::map<std::int64_t, std::vector<Eigen::Isometry3d>> truth;  // stamp -> T_world_camera
  std::map<std::int64_t, std::vector<std::vector<std::uint8_t>>>
      images;  // stamp -> JPEG per camera
  std::vector<dds::Sample<msg::TrackFrameSet>> track_sets;
};

Recording read(const Args& a) {
  const std::size_t nc = a.cameras.size();
  bag::BagReader reader(a.recording);
  Recording rec;
  std::vector<std::optional<geometry::CameraModel>> cal(nc);
  std::map<std::string, std::size_t> image_of, info_of;
  for (std::size_t i = 0; i < nc; ++i) {
    image_of["rt/" + a.cameras[i] + "/camera/image/compressed"] = i;
    info_of["rt/" + a.cameras[i] + "/camera/camera_info"] = i;
  }
  std::vector<std::string> truth_names;
  auto cur = reader.messages();
  while (auto m = cur.next()) {
    const bag::ChannelInfo* ch = reader.channel(m->channel_id);
    if (ch == nullptr) continue;
    const std::string& topic = ch->topic;
    if (topic == "rt/sim/ground_truth") {
      dds::Sample<msg::GroundTruth> g;
      if (!dds::try_decode(m->data, g)) continue;
      std::vector<Eigen::Isometry3d> T(nc);
      std::vector<bool> seen(nc, false);
      for (const auto& r : dds::as_span(g->robots)) {
        const auto it =
            std::find(a.cameras.begin(), a.cameras.end(), std::string(dds::view(r.name)));
        if (it == a.cameras.end()) continue;
        const auto k = static_cast<std::size_t>(it - a.cameras.begin());
        T[k] = dds::to_eigen(r.camera_pose);
        seen[k] = true;
      }
      if (std::all_of(seen.begin(), seen.end(), [](bool b) { return b; }))
        rec.truth[dds::from_msg_time(g->header.stamp).ns] = std::move(T);
    } else if (auto ii = info_of.find(topic); ii != info_of.end()) {
      dds::Sample<ros_msg::CameraInfo> info;
      if (!cal[ii->second] && dds::try_decode(m->data, info))
        cal[ii->second] = dds::camera_model_from(*info, topic);
    } else if (auto im = image_of.find(topic); im != image_of.end()) {
      dds::Sample<ros_msg::CompressedImage> s;
      if (!dds::try_decode(m->data, s)) continue;
      auto& v = rec.images[dds::from_msg_time(s->header.stamp).ns];
      v.resize(nc);
      const auto d = dds::as_span(s->data);
      v[im->second].assign(d.begin(), d.end());
    } else if (topic == "rt/slam/track_set") {
      dds::Sample<msg::TrackFrameSet> s;
      if (dds::try_decode(m->data, s)) rec.track_sets.push_back(std::move(s));
    }
  }
  for (std::size_t i = 0; i < nc; ++i) {
    if (!cal[i])
      throw std::runtime_error(a.recording + ": no readable rt/" + a.cameras[i] +
                               "/camera/camera_info");
    rec.calibrations.push_back(*cal[i]);
  }
  if (rec.truth.empty())
    throw std::runtime_error(a.recording + ": no rt/sim/ground_truth with every camera's robot");
  if (rec.images.empty()) throw std::runtime_error(a.recording + ": no images of the cameras");
  return rec;
}

// The back-end options --set can change (the ones the three-robot analysis varied).
void set_option(CoSlamOptions& o, const std::string& name, double v) {
  const auto integer = [&]() {
    if (v != std::floor(v)) usage_error("--set " + name + ": needs an integer");
    return static_cast<int>(v);
  };
  if (name == "key_frames.translation_m") {
    o.key_frames.translation_m = v;
  } else if (name == "key_frames.min_interval_frames") {
    o.key_frames.min_interval_frames = integer();
  } else if (name == "key_frames.fixed_key_frames") {
    o.key_frames.fixed_key_frames = integer();
  } else if (name == "pose.uncertain_min_frames") {
    o.pose.uncertain_min_frames = integer();
  } else if (name == "pose.per_block") {
    o.pose.per_block = integer();
  } else if (name == "pose.constant_velocity_prior") {
    o.pose.constant_velocity_prior = v != 0.0;
  } else if (name == "pnp.max_iterations") {
    o.pnp.max_iterations = integer();
  } else if (name == "mapping.refine_interval_frames") {
    o.mapping.refine_interval_frames = integer();
  } else if (name == "mapping.max_new_points_per_camera") {
    o.mapping.max_new_points_per_camera = integer();
  } else if (name == "mapping.register_points") {
    o.mapping.register_points = v != 0.0;
  } else if (name == "mapping.inter_camera_interval_frames") {
    o.mapping.inter_camera_interval_frames = integer();
  } else {
    usage_error("--set: unknown option '" + name + "'");
  }
}

CoSlamOptions slam_options(const Args& a, const Recording& rec) {
  CoSlamOptions o;  // the coslam component's defaults, as the distributed manifests run it
  o.camera_names = a.cameras;
  o.calibrations = rec.calibrations;
  for (const auto& t : geometry::default_ar_tags())
    o.init.markers.push_back({t.id, geometry::ar_tag_corners_in_world(t)});
  o.synchronous_ba = true;
  o.scale.signal = ScaleSignal::kCameraHeight;
  o.key_frames.bundle_adjust = a.bundle_adjust;
  for (const auto& [name, v] : a.sets) set_option(o, name, v);
  return o;  // CoSlam's constructor validates (a value out of range is named there)
}

TrackedCameraInput to_input(const feature_tracker::TrackSetData& d) {
  TrackedCameraInput c;
  c.present = true;
  c.stamp = d.stamp;
  c.tracks = d.tracks;
  c.descriptors = d.descriptors;
  if (d.markers_detected) {
    c.markers.emplace();
    for (const auto& mk : d.markers) {
      MarkerObservation o;
      o.id = mk.id;
      for (std::size_t k = 0; k < 4; ++k)
        o.corners_px[k] = Eigen::Vector2d(mk.corners[2 * k], mk.corners[2 * k + 1]);
      c.markers->push_back(o);
    }
  }
  return c;
}

/// Per-camera error statistics of one path.
struct Errors {
  std::vector<double> sum2, max;
  std::vector<int> n;
  std::vector<double> first_over;  // first stamp with error > 0.1 m (NaN: never)
  explicit Errors(std::size_t nc)
      : sum2(nc, 0.0), max(nc, 0.0), n(nc, 0), first_over(nc, std::nan("")) {}
};

class Replay {
 public:
  Replay(const Args& a, const Recording& rec) : a_(a), rec_(rec), o_(slam_options(a, rec)) {}

  Errors run(const std::string& path) {
    const std::size_t nc = a_.cameras.size();
    CoSlam slam(o_);
    have_offset_ = false;
    history_.clear();
    Errors e(nc);
    if (path == "recorded") {
      if (rec_.track_sets.empty())
        throw std::runtime_error(a_.recording + ": no rt/slam/track_set");
      for (const auto& s : rec_.track_sets) {
        const Time stamp = dds::from_msg_time(s->header.stamp);
        if (stamp.seconds() > a_.until_s) break;
        std::vector<TrackedCameraInput> in(nc);
        for (const auto& ts : dds::as_span(s->sets)) {
          const auto d = feature_tracker::from_msg(ts, "recorded track set");
          for (std::size_t i = 0; i < nc; ++i)
            if (d.camera == a_.cameras[i]) in[i] = to_input(d);
        }
        note(in);
        score(slam, slam.process_tracked(stamp, in), e, path);
      }
      return e;
    }
    const int fresh_every = path.rfind("fresh-", 0) == 0 ? std::atoi(path.c_str() + 6) : 0;
    std::vector<std::unique_ptr<feature_tracker::FeatureTracker>> trackers;
    for (std::size_t i = 0; i < nc; ++i)
      trackers.push_back(std::make_unique<feature_tracker::FeatureTracker>(o_.tracker));
    feature_tracker::BriefExtractor brief(o_.tracker.brief);
    std::uint64_t k = 0;
    for (const auto& [ns, jpeg] : rec_.images) {
      const Time stamp{ns};
      if (stamp.seconds() > a_.until_s) break;
      std::vector<cv::Mat> grey(nc);
      for (std::size_t i = 0; i < nc; ++i) {
        if (jpeg[i].empty()) continue;
        grey[i] =
            io::decode_compressed_image(jpeg[i],
                                        io::ImageExpectation{rec_.calibrations[i].width_px,
                                                             rec_.calibrations[i].height_px, 0},
                                        io::ImageColour::grey)
                .image;
      }
      if (path == "images") {
        FrameSetInput set;
        set.stamp = stamp;
        for (std::size_t i = 0; i < nc; ++i)
          set.cameras.push_back(CameraFrameInput{grey[i], stamp});
        std::vector<TrackedCameraInput> none;
        note(none);
        score(slam, slam.process(set), e, path);
        ++k;
        continue;
      }
      std::vector<TrackedCameraInput> in(nc);
      for (std::size_t i = 0; i < nc; ++i) {
        if (grey[i].empty()) continue;
        feature_tracker::TrackSetData d = feature_tracker::make_track_set(
            trackers[i]->process(grey[i], stamp), a_.cameras[i], a_.cameras[i] + "/camera");
        if (!slam.initialized()) {
          d.markers_detected = true;
          feature_tracker::append_markers(detect_markers(grey[i]), d);
        }
        if (fresh_every > 0) {
          brief.set_image(grey[i]);
          std::vector<bool> has(d.tracks.size(), false);
          std::map<std::uint64_t, std::size_t> index;
          for (std::size_t t = 0; t < d.tracks.size(); ++t) index[d.tracks[t].id] = t;
          for (const auto& td : d.descriptors) has[index.at(td.id)] = true;
          for (std::size_t t = 0; t < d.tracks.size(); ++t) {
            const auto& tr = d.tracks[t];
            if (has[t] || (tr.id + k) % static_cast<std::uint64_t>(fresh_every) != 0) continue;
            d.descriptors.push_back({tr.id, brief.compute(cv::Point2f(tr.x_px, tr.y_px))});
          }
        }
        dds::Sample<msg::TrackSet> s;
        feature_tracker::to_msg(d, static_cast<std::uint32_t>(k), *s);
        in[i] = to_input(feature_tracker::from_msg(*s, "robot track set"));
      }
      note(in);
      score(slam, slam.process_tracked(stamp, in), e, path);
      ++k;
    }
    return e;
  }

 private:
  // The tracks' current pixels (for --residuals; the image path's are not exposed: none).
  void note(const std::vector<TrackedCameraInput>& in) {
    uv_.assign(a_.cameras.size(), {});
    for (std::size_t i = 0; i < in.size(); ++i)
      for (const auto& t : in[i].tracks) uv_[i][t.id] = Eigen::Vector2d(t.x_px, t.y_px);
  }

  void score(const CoSlam& slam, const FrameResult& r, Errors& e, const std::string& path) {
    if (!r.initialized) return;
    const auto it = rec_.truth.lower_bound(r.stamp.ns);
    if (it == rec_.truth.end() || it->first - r.stamp.ns > 5'000'000)
      return;  // no truth within 5 ms
    for (std::size_t c = 0; c < r.cameras.size(); ++c) {
      const CameraOutput& co = r.cameras[c];
      if (!co.has_frame || co.state != CameraState::kTracking) continue;
      const double err =
          (co.T_world_camera.translation() - it->second[c].translation()).head<2>().norm();
      if (r.stamp.seconds() >= a_.from_s) {
        e.sum2[c] += err * err;
        e.max[c] = std::max(e.max[c], err);
        ++e.n[c];
      }
      if (err > 0.1 && std::isnan(e.first_over[c])) e.first_over[c] = r.stamp.seconds();
    }
    if (a_.residuals.empty()) return;
    const auto c = static_cast<std::size_t>(
        std::find(a_.cameras.begin(), a_.cameras.end(), a_.residuals) - a_.cameras.begin());
    const double err_c =
        (r.cameras[c].T_world_camera.translation() - it->second[c].translation()).head<2>().norm();
    if (r.ba_applied) {
      std::printf("  %s %.2f s: BA applied (%d cameras, %d points, %.2f px); %s error %.3f m\n",
                  path.c_str(), r.stamp.seconds(), r.ba_cameras, r.ba_points, r.ba_rms_px,
                  a_.residuals.c_str(), err_c);
    }
    if (path == "images") return;
    parallax(r, it->second[c], c, path);
    // The map's frame differs from the world's by the initialisation's error (for r1 on seed
    // 2: 0.18° of rotation, 2 px at the truth): the truth is compared in the map's frame,
    // through the offset estimate·truth⁻¹ taken while the robots still stand.
    if (!have_offset_ && r.stamp.seconds() >= a_.from_s - 0.3) {
      offset_ = r.cameras[c].T_world_camera * it->second[c].inverse();
      have_offset_ = true;
    }
    if (r.frame_index % 3 != 0) return;
    const Eigen::Isometry3d T_est = r.cameras[c].T_world_camera.inverse(),
                            T_true = (offset_ * it->second[c]).inverse();
    std::vector<double> res[2][2];
    for (const auto& [id, p] : slam.map().points()) {
      const std::uint64_t tid = p.track_id[c];
      const int cls = p.point_class == PointClass::kStatic      ? 0
                      : p.point_class == PointClass::kUncertain ? 1
                                                                : -1;
      const auto uv = uv_[c].find(tid);
      if (tid == 0 || cls < 0 || uv == uv_[c].end()) continue;
      for (int w = 0; w < 2; ++w) {
        const Eigen::Vector3d pc = (w == 0 ? T_est : T_true) * p.p_world;
        if (pc.z() > 0.0)
          res[cls][w].push_back((rec_.calibrations[c].project_ideal(pc) - uv->second).norm());
      }
    }
    auto median = [](std::vector<double> v) {
      if (v.empty()) return std::nan("");
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    // The pose's uncertainty: the largest position σ, and the largest σ of the 6-D covariance
    // (m and rad mixed: the translation-rotation ambiguity shows as one large eigenvalue).
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pos(
        r.cameras[c].covariance.topLeftCorner<3, 3>());
    const Eigen::SelfAdjointEigenSolver<Matrix6d> all(r.cameras[c].covariance);
    std::printf(
        "  %s %.2f s %s: static %zu median %.2f px at the estimate, %.2f at the truth; uncertain "
        "%zu median %.2f / %.2f px; error %.3f m; PnP inliers %d, largest position sigma %.4f m, "
        "6-D %.4f\n",
        path.c_str(), r.stamp.seconds(), a_.residuals.c_str(), res[0][0].size(), median(res[0][0]),
        median(res[0][1]), res[1][0].size(), median(res[1][0]), median(res[1][1]), err_c,
        r.cameras[c].num_registered, std::sqrt(std::max(0.0, pos.eigenvalues()(2))),
        std::sqrt(std::max(0.0, all.eigenvalues()(5))));
  }

  // The parallax check of camera c (from its tracks only, not the map): the tracks' bearings
  // now and 30 frames ago, the rotation that explains most of them to 1 px (fit_rotation), and
  // the share it explains, beside the back-end's own check (background tracks only,
  // CameraOutput::parallax_share; printed when it ran in this set, NaN otherwise). A
  // camera that translates past structure at several depths leaves a rotation fewer tracks
  // (the moving target's tracks are never explained, hence ~0.55 while standing); a camera
  // whose estimate does not move while that share falls is frozen.
  void parallax(const FrameResult& r, const Eigen::Isometry3d& truth, std::size_t c,
                const std::string& path) {
    constexpr std::size_t kFrames = 30;
    constexpr double kGatePx = 1.0;
    constexpr int kIterations = 200;
    history_.push_back(Sample{uv_[c], r.cameras[c].T_world_camera, truth});
    if (history_.size() > kFrames + 1) history_.pop_front();
    if (history_.size() <= kFrames || r.frame_index % 3 != 0) return;
    const Sample& then = history_.front();
    const geometry::CameraModel& K = rec_.calibrations[c];
    const Eigen::Matrix3d K_inv = K.camera_matrix().inverse();
    std::vector<Eigen::Vector3d> b0, b1;
    for (const auto& [id, uv] : uv_[c]) {
      const auto old = then.uv.find(id);
      if (old == then.uv.end()) continue;
      b0.push_back((K_inv * Eigen::Vector3d(old->second.x(), old->second.y(), 1.0)).normalized());
      b1.push_back((K_inv * Eigen::Vector3d(uv.x(), uv.y(), 1.0)).normalized());
    }
    if (b0.size() < 10) return;
    const RotationFit fit = fit_rotation(b0, b1, kGatePx / K.fx_px(), kIterations);
    const CameraOutput& co = r.cameras[c];
    std::printf(
        "  %s %.2f s %s parallax: a rotation explains %.2f of %zu tracks over %zu frames; moved "
        "%.3f m estimated, %.3f m true; the back-end's check: background share %.2f, needs %.3f "
        "m, moved %.3f m, suspect %d\n",
        path.c_str(), r.stamp.seconds(), a_.residuals.c_str(), fit.explained_share, b0.size(),
        kFrames, (co.T_world_camera.translation() - then.T_est.translation()).norm(),
        (truth.translation() - then.T_true.translation()).norm(), co.parallax_share,
        co.parallax_translation_m, co.parallax_moved_m, co.translation_suspect ? 1 : 0);
  }

  struct Sample {
    std::map<std::uint64_t, Eigen::Vector2d> uv;
    Eigen::Isometry3d T_est, T_true;  // T_world_camera
  };

  const Args& a_;
  const Recording& rec_;
  CoSlamOptions o_;
  std::vector<std::map<std::uint64_t, Eigen::Vector2d>> uv_;
  Eigen::Isometry3d offset_ = Eigen::Isometry3d::Identity();  // map frame · world⁻¹
  bool have_offset_ = false;
  std::deque<Sample> history_;  // --residuals camera, the last 31 frames
};

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  try {
    const Recording rec = read(a);
    std::printf(
        "%s: %zu image stamps, %zu recorded track sets, %zu truth samples; error of the "
        "camera centre in the floor plane from %.1f s to %.1f s\n",
        a.recording.c_str(), rec.images.size(), rec.track_sets.size(), rec.truth.size(), a.from_s,
        std::min(a.until_s, Time{rec.images.rbegin()->first}.seconds()));
    std::printf(
        "| path | camera | RMS (m) | max (m) | first > 0.1 m (s) |\n|---|---|---|---|---|\n");
    Replay replay(a, rec);
    for (const auto& path : a.paths) {
      const Errors e = replay.run(path);
      for (std::size_t c = 0; c < a.cameras.size(); ++c) {
        const double rms = e.n[c] > 0 ? std::sqrt(e.sum2[c] / e.n[c]) : std::nan("");
        std::printf(
            "| %s | %s | %.3f | %.3f | %s |\n", path.c_str(), a.cameras[c].c_str(), rms, e.max[c],
            std::isnan(e.first_over[c]) ? "never"
                                        : std::to_string(e.first_over[c]).substr(0, 6).c_str());
      }
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_trackset_replay: %s\n", e.what());
    return 2;
  }
  return 0;
}
