#pragma once
/// @file
/// The one conversion between sensor_msgs/CameraInfo and geometry::CameraModel, used by every
/// binding that publishes or reads camera info (camera, sim_camera, coslam, slam_offline
/// recordings). Library encircle::dds_geometry (the DDS edge of components/geometry).
#include <string>

#include "encircle/dds/msg.hpp"
#include "encircle/geometry/camera_model.hpp"

namespace encircle::dds {

/// Fills the calibration fields of a CameraInfo from the model: width, height, distortion_model,
/// D (the model's 4, 5 or 8 coefficients), K, R, P; binning 1 × 1 and an empty ROI (the full
/// image). The header is the caller's (dds::fill_header: stamp and optical frame).
void to_camera_info(const geometry::CameraModel& model, ros_msg::CameraInfo& out);

/// The model a CameraInfo describes (camera_name empty). Conventions of real publishers are
/// accepted: R all zero (not filled) means I, P all zero means [K | 0], D empty means no
/// distortion (with an empty distortion_model: plumb_bob), plumb_bob with OpenCV's 4
/// coefficients means k3 = 0. Everything else must pass CameraModel::validate. Throws
/// InvalidArgument naming `scope` and the field ("coslam: camera_info[r1].k: fx = k[0] = 0:
/// focal length must be > 0", "….distortion_model = 'fisheye': must be one of plumb_bob,
/// rational_polynomial, equidistant").
geometry::CameraModel camera_model_from(const ros_msg::CameraInfo& info,
                                        const std::string& scope = "camera_info");

}  // namespace encircle::dds
