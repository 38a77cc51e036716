#include "encircle/slam_offline/slam_offline.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/core/quantile.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/target.hpp"
#include "encircle/io/csv.hpp"
#include "encircle/io/json.hpp"
#include "recording.hpp"

namespace encircle::slam_offline {
namespace {

using metrics::kNaN;
constexpr std::uint8_t kTargetLabel = 1;  // FrameTruth labels_png: 0 background, 1 target, ...
constexpr const char* kSummaryFormat = "encircle.slam_offline.summary/1";

double sample_quantile(std::vector<double> v, double q) {
  // The reported frame-time figures are order statistics (core/quantile.hpp's kSample rule); an
  // empty run has none.
  if (v.empty()) return kNaN;
  return quantile_in_place(std::span<double>(v), q, QuantileRule::kSample);
}

geometry::Pose2D planar(const Eigen::Isometry3d& T_world_base) {
  const Eigen::Vector3d x_axis = T_world_base.linear().col(0);
  return {T_world_base.translation().x(), T_world_base.translation().y(),
          std::atan2(x_axis.y(), x_axis.x())};
}

/// Ground-truth camera poses by stamp (translation linear, rotation slerp between the bracketing
/// samples when they are at most max_gap apart).
class CameraTruth {
 public:
  CameraTruth(const std::vector<detail::GroundTruthSample>& truth, Duration max_gap)
      : truth_(truth), max_gap_(max_gap) {}
  std::optional<Eigen::Isometry3d> at(const std::string& robot, Time t) const {
    if (truth_.empty() || t < truth_.front().stamp || t > truth_.back().stamp) return std::nullopt;
    const auto it = std::lower_bound(truth_.begin(), truth_.end(), t,
                                     [](const auto& s, Time v) { return s.stamp < v; });
    const auto pose_of = [&](const detail::GroundTruthSample& s) -> const Eigen::Isometry3d* {
      for (std::size_t i = 0; i < s.robots.size(); ++i) {
        if (s.robots[i] == robot) return &s.T_world_camera[i];
      }
      return nullptr;
    };
    const Eigen::Isometry3d* b = pose_of(*it);
    if (b == nullptr) return std::nullopt;
    if (it->stamp == t) return *b;
    const auto& prev = *(it - 1);
    const Eigen::Isometry3d* a = pose_of(prev);
    if (a == nullptr || it->stamp - prev.stamp > max_gap_) return std::nullopt;
    const double f = to_seconds(t - prev.stamp) / to_seconds(it->stamp - prev.stamp);
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.translation() = a->translation() + f * (b->translation() - a->translation());
    out.linear() = Eigen::Quaterniond(a->linear())
                       .slerp(f, Eigen::Quaterniond(b->linear()))
                       .toRotationMatrix();
    return out;
  }

 private:
  const std::vector<detail::GroundTruthSample>& truth_;
  Duration max_gap_;
};

/// The point is seen in at least one view and every view's pixel is labelled target.
bool all_views_on_target(const coslam::PointOutput& p, const std::vector<cv::Mat>& labels) {
  int views = 0;
  for (std::size_t c = 0; c < p.uv_px.size() && c < labels.size(); ++c) {
    const Eigen::Vector2d& uv = p.uv_px[c];
    if (!uv.allFinite()) continue;
    const cv::Mat& L = labels[c];
    const int u = std::clamp(static_cast<int>(std::lround(uv.x())), 0, L.cols - 1);
    const int v = std::clamp(static_cast<int>(std::lround(uv.y())), 0, L.rows - 1);
    if (L.at<std::uint8_t>(v, u) != kTargetLabel) return false;
    ++views;
  }
  return views > 0;
}

metrics::Snapshot snapshot_of(const detail::GroundTruthSample& g) {
  metrics::Snapshot s;
  s.stamp = g.stamp;
  for (std::size_t i = 0; i < g.robots.size(); ++i) {
    metrics::RobotSnapshot r;
    r.name = g.robots[i];
    r.base_truth = g.base[i];
    s.robots.push_back(std::move(r));
  }
  s.target_truth = g.target;
  return s;
}

}  // namespace

coslam::CoSlamOptions default_offline_slam_options() {
  coslam::CoSlamOptions o;
  o.synchronous_ba = true;
  return o;
}

void OfflineSlamOptions::validate() const {
  OptionChecker c("slam_offline");
  c.require(!recording.empty(), "recording", "a recording (MCAP file) is required");
  c.require(!out_dir.empty(), "out_dir", "an output directory is required");
  c.require(!frame_set_topic.empty(), "frame_set_topic", "must not be empty");
  c.gt("sync_tolerance_s", sync_tolerance_s, 0.0).finite("sync_tolerance_s", sync_tolerance_s);
  c.gt("camera_height_m", camera_height_m, 0.0).finite("camera_height_m", camera_height_m);
  c.finite("camera_yaw_offset_deg", camera_yaw_offset_deg);
  c.gt("map_period_s", map_period_s, 0.0).finite("map_period_s", map_period_s);
  std::set<std::string> names;
  for (const auto& cam : cameras) {
    c.require(!cam.empty(), "cameras", "camera names must not be empty");
    c.require(names.insert(cam).second, "cameras", "duplicate camera '" + cam + "'");
  }
  try {
    (void)geometry::ar_tags_from_rows(markers);
  } catch (const std::invalid_argument& e) {
    c.require(false, "markers", e.what());
  }
  c.throw_if_any();
  evaluation.validate();
}

std::vector<std::vector<double>> read_marker_rows(const std::filesystem::path& path) {
  std::ifstream f(path);
  if (!f) throw InvalidArgument("markers file '" + path.string() + "': cannot be read");
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    for (char& c : line) {
      if (c == ',' || c == '\t' || c == '\r') c = ' ';
    }
    std::istringstream in(line);
    std::vector<double> row;
    std::string word;
    while (in >> word) {
      double v = 0.0;
      const auto res = std::from_chars(word.data(), word.data() + word.size(), v);
      if (res.ec != std::errc() || res.ptr != word.data() + word.size() || !std::isfinite(v)) {
        throw InvalidArgument(fmt::format("markers file '{}':{}: '{}' is not a number",
                                          path.string(), line_no, word));
      }
      row.push_back(v);
    }
    if (row.empty()) continue;
    if (row.size() != 6 || row[5] <= 0.0) {
      throw InvalidArgument(
          fmt::format("markers file '{}':{}: expected 6 numbers [id x_m y_m centre_height_m "
                      "yaw_deg side_m > 0], "
                      "got {}",
                      path.string(), line_no, row.size()));
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw InvalidArgument("markers file '" + path.string() + "': no tag rows");
  return rows;
}

std::string OfflineSlamResult::summary_text() const {
  std::ostringstream os;
  std::string names;
  for (const auto& c : cameras) names += (names.empty() ? "" : ", ") + c;
  os << frames << " frame sets (" << names << ")" << (stopped_early ? ", stopped early" : "")
     << "; ";
  if (initialized) {
    os << fmt::format("initialised after {:.2f} s", init_time_s);
  } else {
    os << "never initialised" << (init_failure.empty() ? "" : " (" + init_failure + ")");
  }
  os << fmt::format("; CoSLAM {:.1f} ms median, {:.1f} ms p99 per frame set\n", median_ms, p99_ms);
  if (has_ground_truth) {
    os << fmt::format("ATE (base, floor plane) {:.3f} m, camera centres {:.3f} m;", slam_ate_m,
                      slam_camera_ate_m);
    for (const auto& r : per_robot) {
      os << fmt::format(" {} {:.3f} / {:.3f} m ({} lost)", r.name, r.ate_m, r.camera_ate_m,
                        r.lost_frames);
    }
    os << fmt::format("\nscale: max |ratio - 1| {:.4f}, final ratio {:.4f}\n", slam_scale_error_max,
                      slam_scale_ratio_final);
    os << fmt::format(
        "dynamic points (target moving): precision {:.3f} (3D), recall {:.3f}, target left static "
        "{:.3f}, {:.1f} per frame",
        dynamic_precision, dynamic_recall, target_static_share, dynamic_points_per_frame);
    if (label_frames > 0) {
      os << fmt::format(
          "\nby pixel labels ({} frames): precision {:.3f}, recall {:.3f}, target left static "
          "{:.3f}",
          label_frames, dynamic_precision_labels, dynamic_recall_labels,
          target_static_share_labels);
    }
    os << "\n";
  } else {
    os << "no ground truth in the recording: nothing to evaluate\n";
  }
  if (undecodable_images > 0) os << undecodable_images << " images could not be decoded\n";
  for (const auto& w : warnings) os << "warning: " << w << "\n";
  for (const auto& d : damage) os << "damage: " << d << "\n";
  return os.str();
}

OfflineSlamResult run_slam_offline(const OfflineSlamOptions& o, const ProgressCallback& progress) {
  o.validate();
  detail::Recording rec(o);
  const std::vector<std::string>& cams = rec.cameras();
  const std::size_t nc = cams.size();
  OfflineSlamResult result;
  result.cameras = cams;

  // CoSLAM configured from the recording.
  coslam::CoSlamOptions so = o.slam;
  so.camera_names = cams;
  so.calibrations.clear();
  for (std::size_t i = 0; i < nc; ++i) {
    if (rec.calibration(i)) {
      so.calibrations.push_back(*rec.calibration(i));
      continue;
    }
    const geometry::CameraModel def;  // the seed 000 camera
    so.calibrations.push_back(def);
    rec.warnings().push_back(fmt::format(
        "no rt/{}/camera/camera_info in the recording: default calibration {}x{}, f = {} px",
        cams[i], def.width_px, def.height_px, def.fx_px()));
  }
  if (so.init.markers.empty()) {
    for (const auto& t : geometry::ar_tags_from_rows(o.markers)) {
      so.init.markers.push_back({t.id, geometry::ar_tag_corners_in_world(t)});
    }
  }
  const bool labels = rec.has_frame_truth();
  so.report_observations = so.report_observations || labels;
  coslam::CoSlam slam(so);

  geometry::CameraMount mount;
  mount.height_m = o.camera_height_m;
  mount.yaw_offset_rad = deg_to_rad(o.camera_yaw_offset_deg);
  const Eigen::Isometry3d T_camera_base =
      geometry::camera_pose_in_world(geometry::Pose2D{}, mount).inverse();

  // Ground truth, all of it up front (the recording is finite).
  const auto& gt = rec.ground_truth();
  result.has_ground_truth = !gt.empty();
  geometry::TargetModel target;
  if (!gt.empty()) {
    if (gt.front().target_height_m > 0.0) target.height_m = gt.front().target_height_m;
    if (gt.front().target_radius_m > 0.0) target.radius_m = gt.front().target_radius_m;
  }
  metrics::SlamEvalOptions eo = o.evaluation;
  eo.truth_history_s = 1e9;  // keep the whole recording
  metrics::SlamEvaluator eval(eo, target);
  metrics::TruthHistory truth(seconds_to_duration(eo.truth_history_s),
                              seconds_to_duration(eo.max_truth_gap_s));
  for (const auto& g : gt) {
    const metrics::Snapshot s = snapshot_of(g);
    eval.add_truth(s);
    truth.add(s);
  }
  const CameraTruth camera_truth(gt, seconds_to_duration(eo.max_truth_gap_s));
  if (result.has_ground_truth) {
    for (const auto& c : cams) {
      if (std::find(gt.front().robots.begin(), gt.front().robots.end(), c) ==
          gt.front().robots.end()) {
        rec.warnings().push_back("camera '" + c + "' is not a robot of " + o.ground_truth_topic +
                                 ": its poses are not evaluated");
      }
    }
  }

  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (!std::filesystem::is_directory(o.out_dir)) {
    throw std::runtime_error("slam_offline: cannot create output directory '" + o.out_dir.string() +
                             "'" + (ec ? ": " + ec.message() : ""));
  }
  io::CsvWriter poses(o.out_dir / "poses.csv",
                      {"set_stamp_s", "camera", "stamp_s", "state", "x_m", "y_m", "z_m", "qx", "qy",
                       "qz", "qw", "base_x_m", "base_y_m", "base_yaw_rad"});
  io::CsvWriter dyn(o.out_dir / "dynamic_points.csv", {"stamp_s", "id", "x_m", "y_m", "z_m"});
  std::optional<io::CsvWriter> evalcsv;
  if (result.has_ground_truth) {
    std::vector<std::string> h = {"stamp_s", "initialized"};
    for (const auto& c : cams) {
      for (const char* col : {"state_", "camera_error_m_", "rotation_error_rad_", "base_error_m_"})
        h.push_back(col + c);
    }
    for (const char* col :
         {"scale_ratio", "target_moving", "dynamic_reported", "dynamic_near_target",
          "dynamic_on_surface", "static_on_surface", "static_map_points", "labels",
          "dynamic_on_target_labels", "target_points_labels", "target_dynamic_labels",
          "target_static_labels", "processing_ms"})
      h.emplace_back(col);
    evalcsv.emplace(o.out_dir / "evaluation.csv", h);
  }

  // Per-robot accumulators (camera centres, 3D).
  std::vector<double> cam_sq(nc, 0.0);
  std::vector<std::uint64_t> cam_n(nc, 0), lost(nc, 0);
  std::vector<double> times_ms;
  long lab_reported = 0, lab_on = 0, lab_points = 0, lab_dyn = 0, lab_static = 0;
  std::optional<Time> first_stamp, last_map;
  std::uint64_t undecodable = 0;
  OfflineProgress prog;
  prog.frames_total = rec.frames_total();

  while (auto raw = rec.next()) {
    if (o.max_frames > 0 && result.frames >= o.max_frames) {
      result.stopped_early = true;
      break;
    }
    coslam::FrameSetInput in;
    in.stamp = raw->stamp;
    in.cameras.resize(nc);
    bool any = false;
    for (std::size_t i = 0; i < nc; ++i) {
      const detail::RawFrame& f = raw->frames[i];
      if (!f.present) continue;
      in.cameras[i].stamp = f.stamp;
      if (!f.data.empty()) {
        const cv::Mat bytes(1, static_cast<int>(f.data.size()), CV_8U,
                            const_cast<std::uint8_t*>(f.data.data()));
        in.cameras[i].image = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
      }
      if (in.cameras[i].image.empty()) {
        ++undecodable;
        if (undecodable == 1) {
          rec.warnings().push_back(
              fmt::format("an image of camera '{}' at {:.3f} s does not decode (first of the "
                          "undecodable images)",
                          cams[i], f.stamp.seconds()));
        }
        continue;
      }
      any = true;
    }
    if (!any) continue;  // nothing CoSLAM could use in this set (counted as undecodable)
    if (!first_stamp) first_stamp = in.stamp;
    coslam::FrameResult res;
    try {
      res = slam.process(in);
    } catch (const InvalidArgument& e) {
      throw OfflineError(
          fmt::format("recording '{}': frame set {} at {:.3f} s does not fit the "
                      "configuration: {}",
                      rec.name(), result.frames, in.stamp.seconds(), e.what()));
    }
    ++result.frames;
    if (!res.initialized) result.init_failure = res.init_failure;
    if (res.initialized_now) {
      result.initialized = true;
      result.init_time_s = to_seconds(in.stamp - *first_stamp);
    }
    if (res.initialized && !res.initialized_now) times_ms.push_back(res.times.total_ms);

    // poses.csv and the pose evaluation.
    std::vector<double> cam_err(nc, kNaN), rot_err(nc, kNaN), base_err(nc, kNaN);
    const std::size_t scale_before = eval.scale().size();
    for (std::size_t i = 0; i < nc; ++i) {
      const coslam::CameraOutput& c = res.cameras[i];
      poses.number(in.stamp.seconds()).text(cams[i]).number(c.stamp.seconds());
      poses.text(coslam::to_string(c.state));
      const bool tracking = res.initialized && c.state == coslam::CameraState::kTracking;
      if (res.initialized && !tracking) ++lost[i];
      if (!tracking) {
        for (int k = 0; k < 10; ++k) poses.text("");
        poses.end_row();
        continue;
      }
      const Eigen::Vector3d t = c.T_world_camera.translation();
      const Eigen::Quaterniond q(c.T_world_camera.linear());
      const geometry::Pose2D base = planar(c.T_world_camera * T_camera_base);
      for (const double v :
           {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(), base.x_m, base.y_m, base.yaw_rad})
        poses.number(v);
      poses.end_row();
      if (!result.has_ground_truth) continue;
      const std::size_t before = eval.poses().size();
      eval.add_pose(cams[i], c.stamp, base);
      if (eval.poses().size() > before) base_err[i] = eval.poses().back().position_error_m;
      if (const auto T_true = camera_truth.at(cams[i], c.stamp)) {
        const double e = (t - T_true->translation()).norm();
        cam_err[i] = e;
        rot_err[i] =
            Eigen::AngleAxisd(c.T_world_camera.linear().transpose() * T_true->linear()).angle();
        cam_sq[i] += e * e;
        ++cam_n[i];
      }
    }
    for (const auto& p : res.dynamic_points) {
      dyn.number(in.stamp.seconds()).integer(p.id);
      dyn.number(p.p_world.x()).number(p.p_world.y()).number(p.p_world.z()).end_row();
    }

    // Dynamic points and the (sampled) static map against the truth.
    const metrics::SlamPointsRecord* prec = nullptr;
    if (result.has_ground_truth && res.initialized) {
      std::vector<Eigen::Vector3d> pts;
      pts.reserve(res.dynamic_points.size());
      for (const auto& p : res.dynamic_points) pts.push_back(p.p_world);
      const std::size_t before = eval.points().size();
      eval.add_dynamic_points(in.stamp, std::move(pts));
      if (eval.points().size() > before) prec = &eval.points().back();
      if (!last_map || in.stamp - *last_map >= seconds_to_duration(o.map_period_s)) {
        last_map = in.stamp;
        std::vector<Eigen::Vector3d> map;
        for (const auto& p : slam.map_points(coslam::PointClass::kStatic)) map.push_back(p.p_world);
        eval.add_static_map(in.stamp, std::move(map));
      }
    }

    // Pixel labels, when every camera's frame has them.
    int l_on = -1, l_points = -1, l_dyn = -1, l_static = -1;
    bool have_labels = labels && res.initialized;
    std::vector<cv::Mat> label_images;
    for (std::size_t i = 0; i < nc && have_labels; ++i) {
      const auto* png = rec.labels_png(cams[i], in.cameras[i].stamp);
      if (png == nullptr || in.cameras[i].image.empty()) {
        have_labels = false;
        break;
      }
      const cv::Mat bytes(1, static_cast<int>(png->size()), CV_8U,
                          const_cast<std::uint8_t*>(png->data()));
      cv::Mat L = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
      if (L.empty() || L.type() != CV_8UC1) {
        have_labels = false;
        break;
      }
      label_images.push_back(std::move(L));
    }
    if (have_labels) {
      l_on = l_points = l_dyn = l_static = 0;
      for (const auto& p : res.dynamic_points) l_on += all_views_on_target(p, label_images);
      l_dyn = l_on;
      for (const auto& p : res.observed_points) {
        if (!all_views_on_target(p, label_images)) continue;
        ++l_points;
        if (p.point_class == coslam::PointClass::kStatic) ++l_static;
      }
      const auto tr = truth.at(in.stamp);
      const bool moving =
          tr && std::isfinite(tr->target_speed_mps) && tr->target_speed_mps > eo.moving_speed_mps;
      if (moving) {
        ++result.label_frames;
        lab_reported += static_cast<long>(res.dynamic_points.size());
        lab_on += l_on;
        lab_points += l_points;
        lab_dyn += l_dyn;
        lab_static += l_static;
      }
    }

    if (evalcsv) {
      io::CsvWriter& out = *evalcsv;
      auto count_or_empty = [&out](long v, bool have) {
        if (have)
          out.integer(v);
        else
          out.text("");
      };
      out.number(in.stamp.seconds()).integer(res.initialized ? 1 : 0);
      for (std::size_t i = 0; i < nc; ++i) {
        out.text(coslam::to_string(res.cameras[i].state));
        out.number(cam_err[i]).number(rot_err[i]).number(base_err[i]);
      }
      const double ratio = eval.scale().size() > scale_before ? eval.scale().back().ratio : kNaN;
      out.number(ratio);
      if (prec != nullptr) {
        out.integer(prec->target_moving ? 1 : 0).integer(prec->reported);
        out.integer(prec->near_target).integer(prec->dynamic_on_surface);
        count_or_empty(prec->static_on_surface, prec->have_static_map);
        count_or_empty(prec->static_map_points, prec->have_static_map);
      } else {
        for (int k = 0; k < 6; ++k) out.text("");
      }
      out.integer(have_labels ? 1 : 0);
      for (int v : {l_on, l_points, l_dyn, l_static}) count_or_empty(v, v >= 0);
      out.number(res.times.total_ms).end_row();
    }

    prog.frames_done = result.frames;
    prog.initialized = res.initialized;
    prog.last_frame_ms = res.times.total_ms;
    prog.dynamic_points = res.dynamic_points.size();
    if (progress && !progress(prog)) {
      result.stopped_early = true;
      break;
    }
  }
  slam.finish_bundle_adjustment();
  result.undecodable_images = undecodable;
  result.damage = rec.damage();
  if (result.frames == 0) {
    std::string why = undecodable > 0 ? fmt::format("{} images did not decode", undecodable)
                                      : std::string("no frame set could be read");
    for (const auto& d : result.damage) why += "; damage: " + d;
    throw OfflineError("recording '" + rec.name() + "': nothing to process (" + why + ")");
  }
  if (undecodable > 0) {
    rec.warnings().push_back(
        fmt::format("{} images did not decode: those cameras were missing "
                    "from their sets",
                    undecodable));
  }

  // The final static map.
  {
    io::CsvWriter map(o.out_dir / "map_points.csv", {"id", "x_m", "y_m", "z_m", "sigma_m"});
    for (const auto& p : slam.map_points(coslam::PointClass::kStatic)) {
      map.integer(p.id).number(p.p_world.x()).number(p.p_world.y()).number(p.p_world.z());
      map.number(std::sqrt(p.covariance_m2.trace() / 3.0)).end_row();
    }
    map.close();
  }
  poses.close();
  dyn.close();
  if (evalcsv) evalcsv->close();

  result.median_ms = sample_quantile(times_ms, 0.5);
  result.p99_ms = sample_quantile(times_ms, 0.99);
  if (result.has_ground_truth) {
    const double settle =
        result.initialized && first_stamp ? first_stamp->seconds() + result.init_time_s : 0.0;
    const metrics::SlamSummary s = metrics::summarize_slam(eval, cams, settle);
    result.slam_ate_m = s.ate_m;
    result.slam_scale_error_max = s.scale_error_max;
    result.slam_scale_ratio_final = s.scale_ratio_final;
    result.dynamic_precision = s.dynamic_precision;
    result.dynamic_recall = s.dynamic_recall;
    result.target_static_share = s.target_static_share;
    result.dynamic_points_per_frame = s.dynamic_points_per_frame;
    double sq = 0.0;
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < nc; ++i) {
      RobotResult r;
      r.name = cams[i];
      r.ate_m = s.per_robot[i].ate_m;
      r.max_position_error_m = s.per_robot[i].max_position_error_m;
      r.poses = s.per_robot[i].poses;
      r.camera_ate_m = cam_n[i] ? std::sqrt(cam_sq[i] / static_cast<double>(cam_n[i])) : kNaN;
      r.lost_frames = lost[i];
      sq += cam_sq[i];
      n += cam_n[i];
      result.per_robot.push_back(std::move(r));
    }
    result.slam_camera_ate_m = n ? std::sqrt(sq / static_cast<double>(n)) : kNaN;
    if (result.label_frames > 0) {
      result.has_frame_truth = true;
      if (lab_reported > 0)
        result.dynamic_precision_labels = static_cast<double>(lab_on) / lab_reported;
      if (lab_points > 0) {
        result.dynamic_recall_labels = static_cast<double>(lab_dyn) / lab_points;
        result.target_static_share_labels = static_cast<double>(lab_static) / lab_points;
      }
    }
  } else {
    for (std::size_t i = 0; i < nc; ++i) {
      RobotResult r;
      r.name = cams[i];
      r.lost_frames = lost[i];
      result.per_robot.push_back(std::move(r));
    }
  }
  result.warnings = rec.warnings();

  // summary.json (io/json.hpp: keys in this order, NaN as null)
  {
    using io::json_number;
    io::Json j = io::Json::object();
    j["format"] = kSummaryFormat;
    j["recording"] = o.recording.string();
    j["cameras"] = cams;
    j["frames"] = result.frames;
    j["stopped_early"] = result.stopped_early;
    j["initialized"] = result.initialized;
    j["init_time_s"] = json_number(result.init_time_s);
    j["init_failure"] = result.initialized ? std::string() : result.init_failure;
    j["median_ms"] = json_number(result.median_ms);
    j["p99_ms"] = json_number(result.p99_ms);
    j["undecodable_images"] = result.undecodable_images;
    j["has_ground_truth"] = result.has_ground_truth;
    j["has_frame_truth"] = result.has_frame_truth;
    j["slam_ate_m"] = json_number(result.slam_ate_m);
    j["slam_camera_ate_m"] = json_number(result.slam_camera_ate_m);
    j["slam_scale_error_max"] = json_number(result.slam_scale_error_max);
    j["slam_scale_ratio_final"] = json_number(result.slam_scale_ratio_final);
    j["dynamic_precision"] = json_number(result.dynamic_precision);
    j["dynamic_precision_labels"] = json_number(result.dynamic_precision_labels);
    j["dynamic_recall"] = json_number(result.dynamic_recall);
    j["dynamic_recall_labels"] = json_number(result.dynamic_recall_labels);
    j["target_static_share"] = json_number(result.target_static_share);
    j["target_static_share_labels"] = json_number(result.target_static_share_labels);
    j["dynamic_points_per_frame"] = json_number(result.dynamic_points_per_frame);
    j["label_frames"] = result.label_frames;
    io::Json per_robot = io::Json::object();
    for (const auto& r : result.per_robot) {
      per_robot[r.name] = {{"slam_ate_m", json_number(r.ate_m)},
                           {"slam_camera_ate_m", json_number(r.camera_ate_m)},
                           {"max_position_error_m", json_number(r.max_position_error_m)},
                           {"poses", json_number(r.poses)},
                           {"lost_frames", r.lost_frames}};
    }
    j["per_robot"] = std::move(per_robot);
    j["damage"] = result.damage;
    j["warnings"] = result.warnings;
    io::write_json_file(o.out_dir / "summary.json", j);  // FileError names the path
  }
  result.files = {o.out_dir / "poses.csv", o.out_dir / "dynamic_points.csv",
                  o.out_dir / "map_points.csv", o.out_dir / "summary.json"};
  if (result.has_ground_truth) result.files.push_back(o.out_dir / "evaluation.csv");
  return result;
}

}  // namespace encircle::slam_offline
