#pragma once
/// @file
/// AR tags (ArUco markers) standing in the world: the world description shared by the renderer
/// (which draws them) and CoSLAM (which registers its map to the world with them, seed 000
/// §III-A.1). Frames: README.md of components/geometry.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

#include "encircle/core/angles.hpp"

namespace encircle::geometry {

/// An AR tag standing in the world.
struct ArTag {
  int id = 0;        ///< marker id in its dictionary (DICT_4X4_50 by default)
  double x_m = 0.0;  ///< centre of the black square, world
  double y_m = 0.0;
  double centre_height_m = 0.45;  ///< above the floor
  double yaw_rad = -kPi / 2.0;  ///< direction the printed face looks (outward normal), CCW from +x
  double side_m = 0.2;          ///< side of the black square
};

/// The four corners of a tag's black square in world, in cv::aruco order (top-left, top-right,
/// bottom-right, bottom-left as seen from the front).
inline std::array<Eigen::Vector3d, 4> ar_tag_corners_in_world(const ArTag& t) {
  const Eigen::Vector3d c(t.x_m, t.y_m, t.centre_height_m);
  const Eigen::Vector3d right(-std::sin(t.yaw_rad), std::cos(t.yaw_rad),
                              0.0);  // seen from the front
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const double h = 0.5 * t.side_m;
  return {c - h * right + h * up, c + h * right + h * up, c + h * right - h * up,
          c - h * right - h * up};
}

/// The default tag layout (the simulated lab): ids 0..3, 0.2 m, facing −y (towards robots
/// starting around y ≈ −1.9 looking +y), inside the seed 000 §IV-B rectangle, at different
/// heights so that they are not coplanar.
std::vector<ArTag> default_ar_tags();

/// Tags from manifest rows [id, x_m, y_m, centre_height_m, yaw_deg, side_m] (the `markers`
/// parameter of coslam and sim_camera); no rows: default_ar_tags(). Throws InvalidArgument
/// naming the row and the rule: "tag row 1: expected 6 numbers [id, x_m, y_m, centre_height_m,
/// yaw_deg, side_m], found 5", "tag row 0: x_m = nan: must be finite", "tag row 2: side_m =
/// 0: must be > 0", "tag row 3: id = 1.5: must be a whole number >= 0", "tag rows 0 and 2:
/// both have id 3".
std::vector<ArTag> ar_tags_from_rows(const std::vector<std::vector<double>>& rows);

}  // namespace encircle::geometry
