#pragma once
/// @file
/// The simulated world the cameras see (seed 000 §IV, design.md "Simulation defaults"): a room of
/// textured planes (floor, four walls, ceiling), the target as a textured upright prism, ArUco
/// markers standing near the target's start area for CoSLAM's scale/world-frame initialisation
/// (seed 000 §III-A.1, removed after initialisation), and the other robots as textured boxes.
///
/// Everything is a convex planar textured polygon (Surface). Static surfaces (the room) are built
/// once; dynamic ones (target, robots, markers that are up at time t) are built per frame from
/// FrameInputs. Textures are procedural and seeded: identical options give identical bytes.
/// A Scene is immutable after construction and may be shared by renderers in several threads.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/room.hpp"
#include "encircle/geometry/target.hpp"

namespace encircle::sim_camera {

/// Ground-truth class of a pixel (the FrameTruth labels_png values).
enum class PixelLabel : std::uint8_t {
  kBackground = 0,  ///< room: floor, walls, ceiling (static map material)
  kTarget = 1,
  kMarker = 2,  ///< the whole marker board: black square and its white quiet zone
  kRobot = 3,   ///< another robot's box
  kBall = 4,    ///< a coloured ball (seed 001 §8's table-tennis targets)
};

/// Which part of the scene a surface belongs to.
enum class SurfaceKind : std::uint8_t {
  kFloor,
  kWallNorth,  ///< y = y_max, faces -y
  kWallSouth,  ///< y = y_min, faces +y
  kWallEast,   ///< x = x_max, faces -x
  kWallWest,   ///< x = x_min, faces +x
  kCeiling,
  kTargetSide,
  kTargetTop,
  kMarkerFront,
  kMarkerBack,
  kRobotSide,
  kRobotTop,
};

/// Human-readable name of a surface kind ("floor", "wall_north", ...).
const char* to_string(SurfaceKind kind);

/// One ArUco marker standing in the room, printed on a board with a white quiet zone of one cell.
struct ArucoMarker {
  int id = 0;                     ///< id in SceneOptions::aruco_dictionary
  double x_m = 0.0;               ///< centre of the black square, world x
  double y_m = 0.0;               ///< centre of the black square, world y
  double centre_height_m = 0.45;  ///< centre of the black square above the floor
  double yaw_rad = -kPi / 2.0;  ///< direction the printed face looks (outward normal), CCW from +x
  double side_m = 0.2;          ///< side of the black square (cv::aruco markerLength)
  Time visible_from{0};         ///< standing from this time on
  std::optional<Time> removed_at;  ///< taken away at this time (seed 000: "removed after init")

  /// True when the marker stands in the room at time t: visible_from <= t < removed_at.
  bool visible_at(Time t) const { return t >= visible_from && (!removed_at || t < *removed_at); }
};

/// The four corners of the marker's black square in world, in cv::aruco order (top-left,
/// top-right, bottom-right, bottom-left as seen from the front: clockwise in the image).
std::array<Eigen::Vector3d, 4> marker_corners_in_world(const ArucoMarker& marker);

/// Default markers: DICT_4X4_50 ids 0..3, 0.2 m, facing -y (towards robots starting around
/// y ≈ -1.9 looking +y), standing inside the seed 000 §IV-B 3 m × 1 m rectangle (the target
/// drives its perimeter, not its inside), at different heights so they are not coplanar:
///   id 0 (0.55, 0.50) h 0.30 | id 1 (0.95, 0.70) h 0.65 | id 2 (1.35, 0.50) h 0.35 |
///   id 3 (0.95, 0.35) h 0.14  (centre x, y and height, m). Boards do not overlap in views from
/// x ∈ [-0.5, 2], y ≈ -1.9, and clear the target standing at (0, 0). Visible from t = 0, never
/// removed: set removed_at once the initialisation is done.
std::vector<ArucoMarker> default_aruco_markers();

/// Another robot drawn as a box with a square footprint centred on its base pose.
struct RobotBoxModel {
  double side_m = 0.34;    ///< footprint side (iRobot Create 1 diameter ≈ 0.33 m)
  double height_m = 0.50;  ///< with the on-board computers and the camera mast
};

/// A static textured box (furniture, crates) standing on the floor: near structure for the SLAM,
/// labelled background (it is part of the static scene).
struct StaticBox {
  double x_m = 0.0;         ///< footprint centre, world
  double y_m = 0.0;
  double yaw_rad = 0.0;     ///< footprint orientation
  double side_m = 0.5;      ///< square footprint side
  double height_m = 0.8;
};

/// A coloured ball standing still in the room (seed 001 §8: 40 mm table-tennis balls), drawn by the
/// renderer as an exact sphere (ray-cast, 4×4 supersampled, Lambert-shaded under a fixed light
/// from above) after the planar surfaces, through their depth buffer.
struct Ball {
  Eigen::Vector3d centre_world = Eigen::Vector3d(0, 0, 0.5);
  double radius_m = 0.02;
  std::array<std::uint8_t, 3> bgr{30, 30, 220};  ///< colour at full illumination
};

/// Scene options; every length in metres. Defaults reproduce seed 000 §IV.
struct SceneOptions {
  geometry::Room room;              ///< x ∈ [-3.5, 6.5], y ∈ [-3.5, 4.5], walls 2.5 m high
  bool ceiling = true;              ///< close the room with a textured ceiling at wall height
  double floor_texels_per_m = 400;  ///< the floor is seen from 1.2 m (bottom image row)
  double wall_texels_per_m = 250;
  double ceiling_texels_per_m = 100;  ///< only seen beyond ~5.5 m
  double target_texels_per_m = 800;
  double robot_texels_per_m = 400;
  int marker_texels_per_cell = 20;  ///< marker cell = side / 6 (4×4 bits + black border)
  geometry::TargetModel target;     ///< 0.86 m tall, radius 0.2 m, 8 faces
  RobotBoxModel robot;
  std::vector<ArucoMarker> markers = default_aruco_markers();
  std::vector<StaticBox> boxes;    ///< static furniture (none by default)
  std::vector<Ball> balls;         ///< coloured balls (none by default)
  int aruco_dictionary = 0;        ///< cv::aruco::PREDEFINED_DICTIONARY_NAME, 0 = DICT_4X4_50
  std::uint64_t texture_seed = 1;  ///< seed of every procedural texture

  /// Throws InvalidArgument naming every broken rule ("sim_camera.scene.wall_texels_per_m = 0:
  /// ...").
  void validate() const;
};

/// A grey texture with its mip pyramid (cv::pyrDown chain: level-L texel i is centred on
/// level-0 texel 2^L·i). Level-0 texel (i, j) covers plane coordinates
/// [i, i+1)/texels_per_m × [j, j+1)/texels_per_m.
struct Texture {
  std::vector<cv::Mat> levels;  ///< CV_8UC1, levels[0] full resolution
  double texels_per_m = 0.0;
};

/// Colour tint (BGR gains) of a material; the renderer multiplies the grey texture by it.
enum class Material : std::uint8_t {
  kNone = 0,
  kFloor,
  kWallNorth,
  kWallSouth,
  kWallEast,
  kWallWest,
  kCeiling,
  kTarget,
  kMarker,
  kMarkerBack,
  kRobot,
  kCount
};

/// One textured convex planar polygon in world.
///
/// Texture frame: plane coordinates (s, t) = ((X − origin)·u, (X − origin)·v) in metres, u and v
/// orthonormal; level-0 texel coordinates are (s + s_offset, t + t_offset)·texels_per_m − 0.5
/// (texel centres on integers, OpenCV convention). The front normal is v × u: a viewer on the
/// front side sees u pointing right and v pointing down (like an image).
struct Surface {
  static constexpr int kMaxVertices = 16;
  SurfaceKind kind = SurfaceKind::kFloor;
  PixelLabel label = PixelLabel::kBackground;
  Material material = Material::kNone;
  int object_index = 0;    ///< marker index in SceneOptions::markers, robot index, face index
  bool two_sided = false;  ///< else only drawn when the camera is on the front side
  Eigen::Vector3d origin_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_world = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v_world = Eigen::Vector3d::UnitY();
  Eigen::Vector2d texture_offset_m = Eigen::Vector2d::Zero();
  const Texture* texture = nullptr;
  std::array<Eigen::Vector3d, kMaxVertices> vertices_world = zero_vertices();  ///< convex, in order
  int vertex_count = 0;

  /// An all-zero vertex array (Eigen leaves vectors uninitialised).
  static std::array<Eigen::Vector3d, kMaxVertices> zero_vertices() {
    std::array<Eigen::Vector3d, kMaxVertices> a;
    a.fill(Eigen::Vector3d::Zero());
    return a;
  }
  /// Front normal in world (v × u).
  Eigen::Vector3d front_world() const { return v_world.cross(u_world); }
};

/// What is in the scene at one instant besides the static room.
struct FrameInputs {
  std::optional<geometry::Pose2D> target;  ///< nullopt: no target drawn
  std::vector<geometry::Pose2D>
      other_robots;  ///< drawn as boxes; the camera's own robot is harmless
                     ///< (seen from inside, its one-sided box is culled)
  /// The camera's pose and time at the previous frame (for motion blur); nullopt: no blur.
  struct Previous {
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    Time time;
  };
  std::optional<Previous> previous;
};

/// The first surface a ray meets.
struct SurfaceHit {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double distance_m = 0.0;  ///< λ: the hit is origin + λ·direction
  int surface_index = -1;   ///< index in the surface list the ray was cast against
  SurfaceKind kind = SurfaceKind::kFloor;
  PixelLabel label = PixelLabel::kBackground;
  int object_index = 0;
};

/// The room, the target, the markers and the robot boxes with their textures.
class Scene {
 public:
  /// Validates the options and generates every texture (about a second for the defaults).
  explicit Scene(SceneOptions options);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  const SceneOptions& options() const { return options_; }

  /// The room's surfaces (floor, four walls, ceiling: one polygon each); fixed for the Scene's
  /// life.
  std::span<const Surface> static_surfaces() const { return static_surfaces_; }

  /// Appends the surfaces of the target, the robots and the markers standing at time t.
  /// Throws InvalidArgument on a non-finite pose.
  void append_dynamic_surfaces(const FrameInputs& inputs, Time t, std::vector<Surface>& out) const;

  /// Every surface at time t: static then dynamic (the order renderers and raycast use).
  std::vector<Surface> surfaces_at(const FrameInputs& inputs, Time t) const;

  /// Exact ray cast: the nearest surface hit at origin + λ·direction with λ > min_distance
  /// (λ in units of |direction|: a camera ray with z = 1 in the optical frame gives depths);
  /// one-sided surfaces are hit from their front only (as the renderer draws them).
  static std::optional<SurfaceHit> raycast(std::span<const Surface> surfaces,
                                           const Eigen::Vector3d& origin_world,
                                           const Eigen::Vector3d& direction_world,
                                           double min_distance_m = 0.0);

  /// The texture of the target's side (wrapped around the prism from vertex 0, CCW).
  const Texture& target_side_texture() const { return *target_side_; }

 private:
  void build_room();
  SceneOptions options_;
  std::vector<std::unique_ptr<Texture>> textures_;  // owns every texture
  std::vector<Surface> static_surfaces_;
  const Texture* target_side_ = nullptr;
  const Texture* target_top_ = nullptr;
  const Texture* robot_side_ = nullptr;
  const Texture* robot_top_ = nullptr;
  const Texture* marker_back_ = nullptr;
  std::vector<const Texture*> marker_fronts_;  // one per SceneOptions::markers entry
};

}  // namespace encircle::sim_camera
