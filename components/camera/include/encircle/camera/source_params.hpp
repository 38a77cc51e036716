#pragma once
/// @file
/// The parameters of a camera source, declared once for every component that opens one (camera;
/// stereo_camera, whose two sides share the capture settings) and bound straight into the
/// core's CameraOptions: a default, a doc and a rule (CameraOptions::validate) each exist once.
/// For component bindings: it declares through encircle::runtime's ParamDecl (the camera core
/// itself does not depend on the runtime; only the bindings include this header).
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "encircle/camera/camera.hpp"
#include "encircle/runtime/params.hpp"

namespace encircle::camera {

/// Where a camera's frames come from: `<prefix>source` (device, video, folder),
/// `<prefix>device`, `<prefix>path`, bound into the options `camera` returns. `side` begins the
/// docs ("left ", or "" for a single camera).
template <class P>
void declare_source_location(runtime::ParamDecl<P>& d, const std::string& prefix,
                             const std::string& side, std::function<CameraOptions&(P&)> camera) {
  d.template choice<SourceKind>(prefix + "source",
                                [camera](P& p) -> SourceKind& { return camera(p).source.kind; },
                                "where the " + side + "frames come from",
                                {{"device", SourceKind::kDevice},
                                 {"video", SourceKind::kVideoFile},
                                 {"folder", SourceKind::kImageFolder}});
  d.template param_at<std::string>(
      prefix + "device", [camera](P& p) -> std::string& { return camera(p).source.device; }, "",
      side + "V4L2 device: index (\"0\") or path (\"/dev/video0\")");
  d.template param_at<std::string>(
      prefix + "path", [camera](P& p) -> std::string& { return camera(p).source.path; }, "",
      side + "video file or image folder (source: video / folder)");
}

namespace detail {

/// One parameter written into the same field of every camera `cameras` returns (the first one
/// holds the parsed value, the others get a copy): a stereo rig's sides capture alike.
template <class T, class P>
void shared_camera_param(runtime::ParamDecl<P>& d, const std::string& name,
                         std::function<T&(CameraOptions&)> field,
                         std::function<std::vector<CameraOptions*>(P&)> cameras,
                         const std::string& unit, const std::string& doc) {
  d.template param_at<T>(
      name, [field, cameras](P& p) -> T& { return field(*cameras(p).front()); }, unit, doc);
  runtime::FieldInfo& f = d.fields().back();
  f.parse = [parse = f.parse, field, cameras](void* o, const runtime::ParamNode& n,
                                              std::vector<runtime::Diagnostic>& errors) {
    parse(o, n, errors);
    const std::vector<CameraOptions*> cams = cameras(*static_cast<P*>(o));
    for (std::size_t i = 1; i < cams.size(); ++i) field(*cams[i]) = field(*cams.front());
  };
}

}  // namespace detail

/// How frames are captured and stamped (fps, width_px, height_px, fourcc, clock_offset_s,
/// start_time_s, loop, reconnect_period_s, fail_if_unavailable, use_driver_timestamp): one
/// parameter each, bound into every options `cameras` returns (one camera, or a rig's two).
template <class P>
void declare_capture(runtime::ParamDecl<P>& d,
                     std::function<std::vector<CameraOptions*>(P&)> cameras) {
  using detail::shared_camera_param;
  shared_camera_param<double>(
      d, "fps", [](CameraOptions& c) -> double& { return c.source.fps; }, cameras, "Hz",
      "device: requested rate (0 = driver default); video: playback rate (0 = the file's); "
      "folder: playback rate");
  shared_camera_param<int>(
      d, "width_px", [](CameraOptions& c) -> int& { return c.source.width_px; }, cameras, "px",
      "device: requested width (0 = driver default)");
  shared_camera_param<int>(
      d, "height_px", [](CameraOptions& c) -> int& { return c.source.height_px; }, cameras, "px",
      "device: requested height (0 = driver default)");
  shared_camera_param<std::string>(
      d, "fourcc", [](CameraOptions& c) -> std::string& { return c.source.fourcc; }, cameras, "",
      "device: pixel format (\"MJPG\", \"YUYV\"; empty = driver default)");
  shared_camera_param<double>(
      d, "clock_offset_s", [](CameraOptions& c) -> double& { return c.clock_offset_s; }, cameras,
      "s",
      "added to every clock-derived stamp (a known NTP offset or capture latency, e.g. -0.03)");
  shared_camera_param<double>(
      d, "start_time_s", [](CameraOptions& c) -> double& { return c.start_time_s; }, cameras, "s",
      "video/folder: stamp of the first frame on the system clock (0 = the clock at the first "
      "frame)");
  shared_camera_param<bool>(
      d, "loop", [](CameraOptions& c) -> bool& { return c.loop; }, cameras, "",
      "video/folder: start again at the end (else stop publishing)");
  shared_camera_param<double>(
      d, "reconnect_period_s", [](CameraOptions& c) -> double& { return c.reconnect_period_s; },
      cameras, "s", "a lost source is re-opened this often");
  shared_camera_param<bool>(
      d, "fail_if_unavailable", [](CameraOptions& c) -> bool& { return c.fail_if_unavailable; },
      cameras, "", "a source that cannot be opened at start is an error (else: keep retrying)");
  shared_camera_param<bool>(
      d, "use_driver_timestamp", [](CameraOptions& c) -> bool& { return c.use_driver_timestamp; },
      cameras, "", "device: stamp frames with the V4L2 buffer time instead of the grab return");
}

}  // namespace encircle::camera
