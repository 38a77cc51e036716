#include "encircle/sim_camera/scene.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "encircle/core/check.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "texture.hpp"

namespace encircle::sim_camera {
namespace {

// Texture seeds: one stream per surface family so every plane looks different.
enum SeedSlot : std::uint64_t {
  kSeedFloor = 1,
  kSeedNorth,
  kSeedSouth,
  kSeedEast,
  kSeedWest,
  kSeedCeiling,
  kSeedTargetSide,
  kSeedTargetTop,
  kSeedRobotSide,
  kSeedRobotTop,
  kSeedBoxes = 100  // + 2·i (side), + 2·i + 1 (top) for static box i
};

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t slot) {
  // splitmix64 finaliser: well-separated streams for neighbouring slots.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (slot + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Largest side (texels) a texture may have: warpPerspective samples through 16-bit fixed-point
// maps.
constexpr double kMaxTextureSide = 32000.0;

int texture_side(double metres, double texels_per_m) {
  return std::max(2, static_cast<int>(std::ceil(metres * texels_per_m - 1e-9)));
}

Surface quad(SurfaceKind kind, PixelLabel label, Material material, const Eigen::Vector3d& top_left,
             const Eigen::Vector3d& u, const Eigen::Vector3d& v, double s0, double s1, double t0,
             double t1, const Texture* texture) {
  Surface s;
  s.kind = kind;
  s.label = label;
  s.material = material;
  s.origin_world = top_left;
  s.u_world = u;
  s.v_world = v;
  s.texture = texture;
  s.vertices_world[0] = top_left + s0 * u + t0 * v;
  s.vertices_world[1] = top_left + s1 * u + t0 * v;
  s.vertices_world[2] = top_left + s1 * u + t1 * v;
  s.vertices_world[3] = top_left + s0 * u + t1 * v;
  s.vertex_count = 4;
  return s;
}

void check_pose(const geometry::Pose2D& p, const std::string& what) {
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad)) {
    throw InvalidArgument("sim_camera.scene: " + what + " pose (" + std::to_string(p.x_m) + ", " +
                          std::to_string(p.y_m) + ", " + std::to_string(p.yaw_rad) +
                          "): must be finite");
  }
}

// An upright prism of n side faces (vertex i at angle yaw + angle_offset + 2πi/n), its side
// texture wrapped from vertex 0 counter-clockwise, plus the top cap.
void append_prism(double x, double y, double yaw, int n, double radius, double height,
                  double angle_offset, const Texture* side, const Texture* top,
                  SurfaceKind side_kind, SurfaceKind top_kind, PixelLabel label, Material material,
                  int object_index, std::vector<Surface>& out) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> ring(n);
  for (int i = 0; i < n; ++i) {
    const double a = yaw + angle_offset + 2.0 * kPi * i / n;
    ring[i] = {x + radius * std::cos(a), y + radius * std::sin(a), 0.0};
  }
  const double face_w = 2.0 * radius * std::sin(kPi / n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = ring[i];
    const Eigen::Vector3d& b = ring[(i + 1) % n];
    const Eigen::Vector3d u = (b - a).normalized();  // left to right seen from outside
    Surface s =
        quad(side_kind, label, material, a + height * up, u, -up, 0.0, face_w, 0.0, height, side);
    s.texture_offset_m = {i * face_w, 0.0};  // continuous across the prism's edges
    s.object_index = object_index;
    out.push_back(s);
  }
  // Top cap, seen from above: u along the heading, v to its right (front = v × u = +z).
  Surface cap;
  cap.kind = top_kind;
  cap.label = label;
  cap.material = material;
  cap.object_index = object_index;
  cap.u_world = {std::cos(yaw), std::sin(yaw), 0.0};
  cap.v_world = {std::sin(yaw), -std::cos(yaw), 0.0};
  cap.origin_world = Eigen::Vector3d(x, y, height) - radius * (cap.u_world + cap.v_world);
  cap.texture = top;
  cap.vertex_count = n;
  for (int i = 0; i < n; ++i) cap.vertices_world[i] = ring[i] + height * up;
  out.push_back(cap);
}

}  // namespace

const char* to_string(SurfaceKind kind) {
  switch (kind) {
    case SurfaceKind::kFloor:
      return "floor";
    case SurfaceKind::kWallNorth:
      return "wall_north";
    case SurfaceKind::kWallSouth:
      return "wall_south";
    case SurfaceKind::kWallEast:
      return "wall_east";
    case SurfaceKind::kWallWest:
      return "wall_west";
    case SurfaceKind::kCeiling:
      return "ceiling";
    case SurfaceKind::kTargetSide:
      return "target_side";
    case SurfaceKind::kTargetTop:
      return "target_top";
    case SurfaceKind::kMarkerFront:
      return "marker_front";
    case SurfaceKind::kMarkerBack:
      return "marker_back";
    case SurfaceKind::kRobotSide:
      return "robot_side";
    case SurfaceKind::kRobotTop:
      return "robot_top";
  }
  return "unknown";
}

std::array<Eigen::Vector3d, 4> marker_corners_in_world(const ArucoMarker& m) {
  return geometry::ar_tag_corners_in_world(
      geometry::ArTag{m.id, m.x_m, m.y_m, m.centre_height_m, m.yaw_rad, m.side_m});
}

std::vector<ArucoMarker> default_aruco_markers() {
  std::vector<ArucoMarker> out;
  for (const auto& t : geometry::default_ar_tags()) {
    ArucoMarker m;
    m.id = t.id;
    m.x_m = t.x_m;
    m.y_m = t.y_m;
    m.centre_height_m = t.centre_height_m;
    m.yaw_rad = t.yaw_rad;
    m.side_m = t.side_m;
    out.push_back(m);
  }
  return out;
}

void SceneOptions::validate() const {
  OptionChecker c("sim_camera.scene");
  c.finite("room.x_min_m", room.x_min_m).finite("room.y_min_m", room.y_min_m);
  c.gt("room.x_max_m", room.x_max_m, bound(room.x_min_m, "room.x_min_m"))
      .gt("room.y_max_m", room.y_max_m, bound(room.y_min_m, "room.y_min_m"));
  c.gt("room.wall_height_m", room.wall_height_m, 0.0);
  c.gt("floor_texels_per_m", floor_texels_per_m, 0.0)
      .gt("wall_texels_per_m", wall_texels_per_m, 0.0);
  c.gt("ceiling_texels_per_m", ceiling_texels_per_m, 0.0)
      .gt("target_texels_per_m", target_texels_per_m, 0.0);
  c.gt("robot_texels_per_m", robot_texels_per_m, 0.0);
  for (const auto& b : boxes) {
    c.finite("boxes.x_m", b.x_m).finite("boxes.y_m", b.y_m).finite("boxes.yaw_rad", b.yaw_rad);
    // From thin posts (sim_stereo_camera stands balls and markers on 2-3 cm posts) to furniture.
    c.in("boxes.side_m", b.side_m, 0.01, 5.0).in("boxes.height_m", b.height_m, 0.05, 5.0);
  }
  for (std::size_t i = 0; i < balls.size(); ++i) {
    const std::string f = "balls[" + std::to_string(i) + "]";
    c.require(balls[i].centre_world.allFinite(), (f + ".centre_world").c_str(), "must be finite");
    c.require(std::isfinite(balls[i].radius_m) && balls[i].radius_m > 0.0 && balls[i].radius_m <= 1.0,
              (f + ".radius_m").c_str(), "must be in (0, 1] m");
  }
  c.in("marker_texels_per_cell", marker_texels_per_cell, 2, 200);
  c.gt("target.height_m", target.height_m, 0.0).gt("target.radius_m", target.radius_m, 0.0);
  c.in("target.faces", target.faces, 3, Surface::kMaxVertices);
  c.gt("robot.side_m", robot.side_m, 0.0).gt("robot.height_m", robot.height_m, 0.0);
  c.in("aruco_dictionary", aruco_dictionary, 0, 20);
  if (c.ok()) {
    const double dx = room.x_max_m - room.x_min_m, dy = room.y_max_m - room.y_min_m;
    const double largest =
        std::max({std::max(dx, dy) * floor_texels_per_m, std::max(dx, dy) * wall_texels_per_m,
                  room.wall_height_m * wall_texels_per_m, std::max(dx, dy) * ceiling_texels_per_m,
                  2.0 * kPi * target.radius_m * target_texels_per_m});
    c.require(largest <= kMaxTextureSide, "texels_per_m",
              "must keep every texture within " + std::to_string(static_cast<long>(kMaxTextureSide)) +
                  " texels",
              "one would be " + std::to_string(static_cast<long>(largest)) + " wide");
  }
  std::set<int> ids;
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const auto& m = markers[i];
    const std::string f = "markers[" + std::to_string(i) + "]";
    c.require(std::isfinite(m.x_m) && std::isfinite(m.y_m) && std::isfinite(m.yaw_rad) &&
                  std::isfinite(m.centre_height_m),
              f.c_str(), "position and yaw must be finite");
    c.require(m.side_m > 0.0 && std::isfinite(m.side_m), f.c_str(), "side_m must be > 0");
    c.require(m.centre_height_m >= 0.0, f.c_str(), "centre_height_m must be >= 0");
    c.require(!m.removed_at || *m.removed_at > m.visible_from, f.c_str(),
              "removed_at must be after visible_from");
    c.require(ids.insert(m.id).second, f.c_str(), "id must differ from every other marker's",
              "id " + std::to_string(m.id) + " is used twice");
  }
  c.throw_if_any();
}

Scene::Scene(SceneOptions options) : options_(std::move(options)) {
  options_.validate();
  const auto add = [this](cv::Mat img, double tpm) {
    textures_.push_back(std::make_unique<Texture>(detail::make_texture(std::move(img), tpm)));
    return textures_.back().get();
  };
  const std::uint64_t seed = options_.texture_seed;
  const auto& t = options_.target;
  const double perimeter = t.faces * 2.0 * t.radius_m * std::sin(kPi / t.faces);
  target_side_ =
      add(detail::generate_texture(texture_side(perimeter, options_.target_texels_per_m),
                                   texture_side(t.height_m, options_.target_texels_per_m),
                                   options_.target_texels_per_m, detail::target_style(),
                                   mix_seed(seed, kSeedTargetSide)),
          options_.target_texels_per_m);
  const int cap = texture_side(2.0 * t.radius_m, options_.target_texels_per_m);
  target_top_ =
      add(detail::generate_texture(cap, cap, options_.target_texels_per_m, detail::target_style(),
                                   mix_seed(seed, kSeedTargetTop)),
          options_.target_texels_per_m);
  const auto& r = options_.robot;
  robot_side_ =
      add(detail::generate_texture(texture_side(4.0 * r.side_m, options_.robot_texels_per_m),
                                   texture_side(r.height_m, options_.robot_texels_per_m),
                                   options_.robot_texels_per_m, detail::robot_style(),
                                   mix_seed(seed, kSeedRobotSide)),
          options_.robot_texels_per_m);
  const int rtop = texture_side(r.side_m, options_.robot_texels_per_m);
  robot_top_ = add(detail::generate_texture(rtop, rtop, options_.robot_texels_per_m,
                                            detail::robot_style(), mix_seed(seed, kSeedRobotTop)),
                   options_.robot_texels_per_m);
  marker_back_ = add(cv::Mat(8, 8, CV_8UC1, cv::Scalar(200)), 1.0);
  for (const auto& m : options_.markers) {
    cv::Mat board = detail::marker_board_texture(options_.aruco_dictionary, m.id,
                                                 options_.marker_texels_per_cell);
    const int cells =
        board.cols / options_.marker_texels_per_cell - 2;  // marker cells without the quiet zone
    marker_fronts_.push_back(add(board, options_.marker_texels_per_cell * cells / m.side_m));
  }
  build_room();
}

Scene::~Scene() = default;

void Scene::build_room() {
  const auto& rm = options_.room;
  const double X = rm.x_max_m - rm.x_min_m, Y = rm.y_max_m - rm.y_min_m, H = rm.wall_height_m;
  const std::uint64_t seed = options_.texture_seed;
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(),
                        ez = Eigen::Vector3d::UnitZ();

  const auto plane = [&](SurfaceKind kind, Material material, const Eigen::Vector3d& top_left,
                         const Eigen::Vector3d& u, const Eigen::Vector3d& v, double w, double h,
                         double tpm, const detail::TextureStyle& style, std::uint64_t slot) {
    textures_.push_back(std::make_unique<Texture>(
        detail::make_texture(detail::generate_texture(texture_side(w, tpm), texture_side(h, tpm),
                                                      tpm, style, mix_seed(seed, slot)),
                             tpm)));
    Surface s = quad(kind, PixelLabel::kBackground, material, top_left, u, v, 0.0, w, 0.0, h,
                     textures_.back().get());
    s.two_sided = true;  // a camera outside the room still sees consistent walls
    static_surfaces_.push_back(s);
  };
  const double ft = options_.floor_texels_per_m, wt = options_.wall_texels_per_m;
  plane(SurfaceKind::kFloor, Material::kFloor, {rm.x_min_m, rm.y_max_m, 0.0}, ex, -ey, X, Y, ft,
        detail::floor_style(), kSeedFloor);
  plane(SurfaceKind::kWallNorth, Material::kWallNorth, {rm.x_min_m, rm.y_max_m, H}, ex, -ez, X, H,
        wt, detail::wall_style(), kSeedNorth);
  plane(SurfaceKind::kWallSouth, Material::kWallSouth, {rm.x_max_m, rm.y_min_m, H}, -ex, -ez, X, H,
        wt, detail::wall_style(), kSeedSouth);
  plane(SurfaceKind::kWallEast, Material::kWallEast, {rm.x_max_m, rm.y_max_m, H}, -ey, -ez, Y, H,
        wt, detail::wall_style(), kSeedEast);
  plane(SurfaceKind::kWallWest, Material::kWallWest, {rm.x_min_m, rm.y_min_m, H}, ey, -ez, Y, H, wt,
        detail::wall_style(), kSeedWest);
  for (std::size_t i = 0; i < options_.boxes.size(); ++i) {
    const StaticBox& b = options_.boxes[i];
    const double tpm = options_.robot_texels_per_m;
    textures_.push_back(std::make_unique<Texture>(detail::make_texture(
        detail::generate_texture(texture_side(4.0 * b.side_m, tpm), texture_side(b.height_m, tpm), tpm,
                                 detail::wall_style(), mix_seed(seed, kSeedBoxes + 2 * i)),
        tpm)));
    const Texture* side = textures_.back().get();
    textures_.push_back(std::make_unique<Texture>(detail::make_texture(
        detail::generate_texture(texture_side(b.side_m, tpm), texture_side(b.side_m, tpm), tpm,
                                 detail::floor_style(), mix_seed(seed, kSeedBoxes + 2 * i + 1)),
        tpm)));
    const Texture* top = textures_.back().get();
    append_prism(b.x_m, b.y_m, b.yaw_rad, 4, b.side_m / std::sqrt(2.0), b.height_m, kPi / 4.0, side, top,
                 SurfaceKind::kRobotSide, SurfaceKind::kRobotTop, PixelLabel::kBackground, Material::kWallEast,
                 -1, static_surfaces_);
  }
  if (options_.ceiling) {
    plane(SurfaceKind::kCeiling, Material::kCeiling, {rm.x_min_m, rm.y_min_m, H}, ex, ey, X, Y,
          options_.ceiling_texels_per_m, detail::ceiling_style(), kSeedCeiling);
  }
}

void Scene::append_dynamic_surfaces(const FrameInputs& inputs, Time t,
                                    std::vector<Surface>& out) const {
  if (inputs.target) {
    check_pose(*inputs.target, "target");
    const auto& m = options_.target;
    append_prism(inputs.target->x_m, inputs.target->y_m, inputs.target->yaw_rad, m.faces,
                 m.radius_m, m.height_m, 0.0, target_side_, target_top_, SurfaceKind::kTargetSide,
                 SurfaceKind::kTargetTop, PixelLabel::kTarget, Material::kTarget, 0, out);
  }
  for (std::size_t i = 0; i < inputs.other_robots.size(); ++i) {
    const auto& p = inputs.other_robots[i];
    check_pose(p, "other_robots[" + std::to_string(i) + "]");
    const auto& r = options_.robot;
    append_prism(p.x_m, p.y_m, p.yaw_rad, 4, r.side_m / std::sqrt(2.0), r.height_m, kPi / 4.0,
                 robot_side_, robot_top_, SurfaceKind::kRobotSide, SurfaceKind::kRobotTop,
                 PixelLabel::kRobot, Material::kRobot, static_cast<int>(i), out);
  }
  for (std::size_t i = 0; i < options_.markers.size(); ++i) {
    const auto& m = options_.markers[i];
    if (!m.visible_at(t)) continue;
    const Texture* tex = marker_fronts_[i];
    const double board = tex->levels[0].cols / tex->texels_per_m;  // marker + quiet zone, m
    const Eigen::Vector3d c(m.x_m, m.y_m, m.centre_height_m);
    const Eigen::Vector3d u(-std::sin(m.yaw_rad), std::cos(m.yaw_rad), 0.0),
        v = -Eigen::Vector3d::UnitZ();
    Surface front = quad(SurfaceKind::kMarkerFront, PixelLabel::kMarker, Material::kMarker,
                         c - 0.5 * board * (u + v), u, v, 0.0, board, 0.0, board, tex);
    front.object_index = static_cast<int>(i);
    out.push_back(front);
    Surface back = quad(SurfaceKind::kMarkerBack, PixelLabel::kMarker, Material::kMarkerBack,
                        c + 0.5 * board * (u - v), -u, v, 0.0, board, 0.0, board, marker_back_);
    back.object_index = static_cast<int>(i);
    out.push_back(back);
  }
}

std::vector<Surface> Scene::surfaces_at(const FrameInputs& inputs, Time t) const {
  std::vector<Surface> out(static_surfaces_.begin(), static_surfaces_.end());
  append_dynamic_surfaces(inputs, t, out);
  return out;
}

std::optional<SurfaceHit> Scene::raycast(std::span<const Surface> surfaces,
                                         const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                         double min_distance_m) {
  std::optional<SurfaceHit> best;
  for (std::size_t k = 0; k < surfaces.size(); ++k) {
    const Surface& s = surfaces[k];
    const Eigen::Vector3d f = s.front_world();
    const double denom = f.dot(dir);
    if (std::abs(denom) < 1e-15) continue;
    if (!s.two_sided && denom >= 0.0) continue;  // seen from behind
    const double lambda = f.dot(s.origin_world - origin) / denom;
    if (!(lambda > min_distance_m) || (best && lambda >= best->distance_m)) continue;
    const Eigen::Vector3d x = origin + lambda * dir;
    // Inside the convex polygon: the point is on the same side of every edge (plane coordinates).
    int positive = 0, negative = 0;
    for (int i = 0; i < s.vertex_count; ++i) {
      const Eigen::Vector3d& a = s.vertices_world[i];
      const Eigen::Vector3d& b = s.vertices_world[(i + 1) % s.vertex_count];
      const double side = (b - a).cross(x - a).dot(f);
      if (side > 1e-12) ++positive;
      if (side < -1e-12) ++negative;
    }
    if (positive > 0 && negative > 0) continue;
    SurfaceHit h;
    h.p_world = x;
    h.distance_m = lambda;
    h.surface_index = static_cast<int>(k);
    h.kind = s.kind;
    h.label = s.label;
    h.object_index = s.object_index;
    best = h;
  }
  return best;
}

}  // namespace encircle::sim_camera
