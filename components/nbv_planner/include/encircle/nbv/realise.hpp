#pragma once
/// @file
/// Realising a planned rig pose with a mobile base (seed 001 §11-12; the second stage of the
/// NBV, research/nbv_hw_anchors.md §1.4 "realising a relative motion with a mobile camera").
/// Three bases:
///  - holonomic body (the seed's simulation): the body goes straight to the pose that puts the rig
///    at the view — position, lift and heading are all commanded;
///  - Create + pan servo (§12): the base drives to the view's position on the floor (its heading
///    is whatever the drive leaves it with), and the pan joint turns the rig so it looks the way
///    the view asks, correcting the base's heading continuously: pan = look − heading − mount yaw;
///  - Create without servo (§12's first attempt): the camera is fixed to the base, so the base
///    must end with heading = look − mount yaw: rotate to face the position, translate, rotate to
///    that heading (goto_controller's rotate_translate_rotate law).
/// The rig is taken to sit on the base's vertical axis (the pan axis through the base centre:
/// mount forward/left offsets 0, as on the seed's Create); its height is the mount's.
#include <optional>

namespace encircle::nbv {

/// The pan angle that makes the rig look along `look_yaw_rad` on a base heading `base_yaw_rad`
/// with the camera `mount_yaw_rad` from the heading at pan 0: wrap(look − base − mount), shifted
/// by ±2π to the equivalent inside [min, max] nearest `current_pan_rad` (a 360° gearbox can reach
/// some angles two ways). nullopt when no equivalent lies inside the limits.
std::optional<double> pan_for_look(double look_yaw_rad, double base_yaw_rad, double mount_yaw_rad,
                                   double current_pan_rad, double min_pan_rad, double max_pan_rad);

/// Holonomic body pose for a rig view: the body heading that points the mount along the look
/// (look − mount yaw) and the lift that puts the rig at the view's height (rig height − mount
/// height).
struct BodyGoal {
  double x_m = 0.0;
  double y_m = 0.0;
  double lift_m = 0.0;
  double yaw_rad = 0.0;
};
BodyGoal holonomic_goal(double rig_x_m, double rig_y_m, double rig_z_m, double look_yaw_rad,
                        double mount_yaw_rad, double mount_height_m);

}  // namespace encircle::nbv
