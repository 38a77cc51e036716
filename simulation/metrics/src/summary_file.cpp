// summary.json: write and read (files.hpp). The key lists below are the file's schema: one
// visitor per object lists its numeric keys in file order, used by the writer and the reader.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>

#include "encircle/io/json.hpp"
#include "encircle/metrics/files.hpp"

namespace encircle::metrics {
namespace {

using io::Json;

constexpr const char* kFormat = "encircle.metrics.summary/1";
constexpr const char* kSurroundRule =
    "surround_time_s = first sample at which >= 2 cameras see the whole target and keep seeing it "
    "for surround_hold_s (null: never)";
constexpr const char* kSettleRule =
    "error and position-error statistics use samples with time_s >= settle_time_s = "
    "surround_time_s + settle_delay_s (first sample time when never surrounded); "
    "frac_time_target_seen_by_2plus uses samples with time_s >= surround_time_s; "
    "minimum distances use the whole run";

constexpr const char* kSlamRule =
    "SLAM samples are compared with ground truth interpolated at their own stamps. "
    "slam_ate_m: RMS of |estimated - true base position| (floor plane) of every rt/<r>/pose sample "
    "from the first on, all robots pooled (per_robot: each robot), no re-alignment; "
    "slam_ate_aligned_m: the same after the one rigid motion of the floor plane that minimises it "
    "(all robots together; slam_alignment_offset_m, slam_alignment_yaw_rad: that motion); "
    "slam_scale_error_max: max |estimated / true distance between the first two robots - 1| from "
    "settle_time_s on; target region: within slam_target_margin_m of the solid cylinder "
    "circumscribing the target prism; dynamic_precision: dynamic points in the target region / all "
    "reported, samples while the "
    "target moves; dynamic_recall = D / (D + S) and target_static_share = S / (D + S), D: dynamic "
    "points and S: points of the latest rt/slam/map_points map in the target region above "
    "slam_floor_margin_m, "
    "summed over dynamic-point samples while the target moves (null without rt/slam/map_points); "
    "see simulation/metrics/README-slam.md";

constexpr const char* kDropoutRule =
    "a robot whose orbit controller (rt/<r>/orbit/state) was heard and then silent for longer than "
    "dropout_timeout_s dropped out at its last state (time_s) until heard again (rejoined_s); one "
    "within 2 x dropout_timeout_s of the end is the run's shutdown, not reported. The top-level "
    "figures are the whole team's; 'team' has the same figures with each dropped robot out from "
    "time_s to rejoined_s: not a camera seeing the target, nobody's neighbour, its own errors not "
    "judged, but still in the closest approaches. The success criteria judge 'team'";

// Each visitor calls f(key, value, required) for every numeric field of one object, in file
// order; S is const for the writer. `required` keys must be present in a file.

template <class E, class F>
void orbit_abs_numbers(E& e, F&& f) {
  f("mean_abs_yaw_error_rad", e.yaw_rad.mean, true);
  f("max_abs_yaw_error_rad", e.yaw_rad.max, true);
  f("est_mean_abs_yaw_error_rad", e.est_yaw_rad.mean, false);
  f("est_max_abs_yaw_error_rad", e.est_yaw_rad.max, false);
  f("mean_abs_ratio_error", e.ratio.mean, true);
  f("max_abs_ratio_error", e.ratio.max, true);
  f("est_mean_abs_ratio_error", e.est_ratio.mean, false);
  f("est_max_abs_ratio_error", e.est_ratio.max, false);
  f("mean_abs_neighbour_error_rad", e.neighbour_rad.mean, true);
  f("max_abs_neighbour_error_rad", e.neighbour_rad.max, true);
  f("est_mean_abs_neighbour_error_rad", e.est_neighbour_rad.mean, false);
  f("est_max_abs_neighbour_error_rad", e.est_neighbour_rad.max, false);
}

template <class E, class F>
void orbit_discrepancy_numbers(E& e, F&& f) {
  f("mean_abs_yaw_error_discrepancy_rad", e.yaw_discrepancy_rad, false);
  f("mean_abs_ratio_error_discrepancy", e.ratio_discrepancy, false);
  f("mean_abs_neighbour_error_discrepancy_rad", e.neighbour_discrepancy_rad, false);
}

template <class S, class F>
void summary_numbers(S& s, F&& f) {
  f("start_time_s", s.start_time_s, true);
  f("end_time_s", s.end_time_s, true);
  f("duration_s", s.duration_s, true);
  f("target_path_progress", s.target_path_progress, false);
  f("surround_time_s", s.surround_time_s, true);
  f("settle_time_s", s.settle_time_s, true);
  f("frac_time_target_seen_by_2plus", s.frac_time_target_seen_by_2plus, true);
  f("min_cameras_seeing_target_after_surround", s.min_cameras_seeing_target_after_surround, false);
  f("min_robot_robot_distance_m", s.min_robot_robot_distance_m, true);
  f("min_robot_target_distance_m", s.min_robot_target_distance_m, true);
  f("min_robot_wall_distance_m", s.min_robot_wall_distance_m, false);
  orbit_abs_numbers(s.errors, f);
  f("neighbour_error_settle_time_s", s.neighbour_error_settle_time_s, false);
  orbit_discrepancy_numbers(s.errors, f);
  f("mean_robot_position_error_m", s.errors.position_m.mean, false);
  f("max_robot_position_error_m", s.errors.position_m.max, false);
  f("mean_target_position_error_m", s.target_position_m.mean, false);
  f("max_target_position_error_m", s.target_position_m.max, false);
  f("realtime_factor", s.realtime_factor, true);
}

template <class R, class F>
void robot_numbers(R& r, F&& f) {
  f("frac_time_sees_target", r.frac_time_sees_target, false);
  f("min_target_distance_m", r.min_target_distance_m, false);
  f("min_wall_distance_m", r.min_wall_distance_m, false);
  orbit_abs_numbers(r.errors, f);
  orbit_discrepancy_numbers(r.errors, f);
  f("mean_position_error_m", r.errors.position_m.mean, false);
  f("max_position_error_m", r.errors.position_m.max, false);
}

template <class S, class F>
void slam_numbers(S& s, F&& f) {
  f("slam_ate_m", s.ate_m, false);
  f("slam_ate_aligned_m", s.ate_aligned_m, false);
  f("slam_alignment_offset_m", s.alignment_offset_m, false);
  f("slam_alignment_yaw_rad", s.alignment_yaw_rad, false);
  f("slam_max_position_error_m", s.max_position_error_m, false);
  f("slam_mean_abs_yaw_error_rad", s.mean_abs_yaw_error_rad, false);
  f("slam_scale_error_max", s.scale_error_max, false);
  f("slam_scale_error_mean", s.scale_error_mean, false);
  f("slam_scale_ratio_final", s.scale_ratio_final, false);
  f("slam_scale_samples", s.scale_samples, false);
  f("dynamic_precision", s.dynamic_precision, false);
  f("dynamic_recall", s.dynamic_recall, false);
  f("target_static_share", s.target_static_share, false);
  f("slam_dynamic_points_per_frame", s.dynamic_points_per_frame, false);
  f("slam_poses_evaluated", s.poses_evaluated, false);
  f("slam_point_frames", s.point_frames, false);
  f("slam_unmatched_samples", s.unmatched_samples, false);
  f("slam_target_margin_m", s.target_margin_m, false);
  f("slam_floor_margin_m", s.floor_margin_m, false);
}

template <class R, class F>
void slam_robot_numbers(R& r, F&& f) {
  f("slam_ate_m", r.ate_m, false);
  f("slam_max_position_error_m", r.max_position_error_m, false);
  f("slam_mean_abs_yaw_error_rad", r.mean_abs_yaw_error_rad, false);
  f("slam_poses", r.poses, false);
}

template <class C, class F>
void config_numbers(C& c, F&& f) {
  f("desired_ratio", c.desired_ratio, true);
  f("desired_target_distance_m", c.desired_target_distance_m, true);
  f("desired_neighbour_angle_rad", c.desired_neighbour_angle_rad, true);
  f("desired_neighbour_distance_m", c.desired_neighbour_distance_m, false);
  f("horizontal_fov_rad", c.horizontal_fov_rad, true);
  f("camera_yaw_offset_rad", c.camera_yaw_offset_rad, false);
  f("focal_px", c.focal_px, false);
  f("image_height_px", c.image_height_px, false);
  f("target_height_m", c.target_height_m, false);
  f("target_radius_m", c.target_radius_m, false);
  f("settle_delay_s", c.settle_delay_s, false);
  f("surround_hold_s", c.surround_hold_s, false);
  f("neighbour_band_rad", c.neighbour_band_rad, false);
}

/// A writer visitor: each number into `obj`.
struct Put {
  Json& obj;
  void operator()(const char* key, double v, bool /*required*/) const {
    obj[key] = io::json_number(v);
  }
};

// ---- reading ------------------------------------------------------------------------------

/// Reads typed members, naming the file and the key's path in errors.
class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw FormatError(source_ + ": " + what);
  }
  const Json& object(const Json& v, const std::string& where) const {
    if (!v.is_object()) fail(where + " must be an object, not " + v.type_name());
    return v;
  }
  const Json* member(const Json& obj, const std::string& key, bool required,
                     const std::string& where) const {
    const auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) fail(where + ": missing required key '" + key + "'");
      return nullptr;
    }
    return &*it;
  }
  /// Number or null (NaN).
  double number(const Json& v, const std::string& key) const {
    if (v.is_null()) return kNaN;
    if (!v.is_number()) fail("'" + key + "' must be a number or null, not " + v.type_name());
    return v.get<double>();
  }
  bool boolean(const Json& v, const std::string& key) const {
    if (!v.is_boolean()) fail("'" + key + "' must be true or false, not " + v.type_name());
    return v.get<bool>();
  }
  std::string string(const Json& v, const std::string& key) const {
    if (!v.is_string()) fail("'" + key + "' must be a string, not " + v.type_name());
    return v.get<std::string>();
  }
  /// A visitor filling numbers from `obj` ("where" names the object in messages).
  auto numbers(const Json& obj, const std::string& where) const {
    return [this, &obj, where](const char* key, double& out, bool required) {
      if (const Json* m = member(obj, key, required, where)) {
        out = number(*m, where == "summary" ? std::string(key) : where + "." + key);
      }
    };
  }

 private:
  const std::string& source_;
};

}  // namespace

std::string summary_to_json(const Summary& s) {
  Json doc = Json::object();
  doc["format"] = kFormat;
  doc["robots"] = s.robots;
  doc["num_samples"] = s.num_samples;
  doc["target_path_completed"] = s.target_path_completed;
  doc["surround_rule"] = kSurroundRule;
  doc["settle_rule"] = kSettleRule;
  summary_numbers(s, Put{doc});
  doc["target_error_mean_m"] = io::json_number(s.target_position_m.mean);  // the name
  if (s.slam.evaluated) {
    doc["slam_evaluated"] = true;
    doc["slam_rule"] = kSlamRule;
    slam_numbers(s.slam, Put{doc});
  }

  Json config = Json::object();
  config_numbers(s.config, Put{config});
  if (s.config.has_room) {
    const geometry::Room& room = s.config.room;
    config["room"] = {{"x_min_m", io::json_number(room.x_min_m)},
                      {"x_max_m", io::json_number(room.x_max_m)},
                      {"y_min_m", io::json_number(room.y_min_m)},
                      {"y_max_m", io::json_number(room.y_max_m)}};
  } else {
    config["room"] = nullptr;
  }
  config["neighbour_of"] = Json::object();
  for (const auto& [robot, neighbour] : s.config.neighbour_of) {
    config["neighbour_of"][robot] = neighbour;
  }
  config["closest_neighbour_fallback"] = s.config.closest_neighbour_fallback;
  doc["config"] = std::move(config);

  Json per_robot = Json::object();
  for (const auto& r : s.per_robot) {
    Json jr = Json::object();
    jr["neighbour"] = r.neighbour;
    robot_numbers(r, Put{jr});
    if (s.slam.evaluated) {
      for (const auto& sr : s.slam.per_robot) {
        if (sr.name == r.name) slam_robot_numbers(sr, Put{jr});
      }
    }
    per_robot[r.name] = std::move(jr);
  }
  doc["per_robot"] = std::move(per_robot);
  if (!s.dropouts.empty()) {
    Json events = Json::array();
    for (const auto& e : s.dropouts) {
      Json je = Json::object();
      je["robot"] = e.robot;
      je["host"] = e.host;
      je["time_s"] = io::json_number(e.time_s);
      je["detected_s"] = io::json_number(e.detected_s);
      je["rejoined_s"] = io::json_number(e.rejoined_s);
      events.push_back(std::move(je));
    }
    doc["dropouts"] = std::move(events);
    doc["dropout_rule"] = kDropoutRule;
    doc["dropout_timeout_s"] = io::json_number(s.dropout_timeout_s);
    if (s.team) {
      const Summary& t = *s.team;
      Json team = Json::object();
      team["num_samples"] = t.num_samples;
      team["target_path_completed"] = t.target_path_completed;
      summary_numbers(t, Put{team});
      Json team_robots = Json::object();
      for (const auto& r : t.per_robot) {
        Json jr = Json::object();
        jr["neighbour"] = r.neighbour;
        robot_numbers(r, Put{jr});
        team_robots[r.name] = std::move(jr);
      }
      team["per_robot"] = std::move(team_robots);
      doc["team"] = std::move(team);
    }
  }
  return io::to_text(doc);
}

void write_summary_json(const std::string& path, const Summary& summary) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("metrics: cannot open '" + path + "' for writing");
  f << summary_to_json(summary);
  f.close();
  if (!f) throw std::runtime_error("metrics: failed writing '" + path + "'");
}

Summary parse_summary_json(std::string_view text, const std::string& source) {
  const Json doc = io::parse_json(text, source);
  const Reader rd(source);
  rd.object(doc, "the document");
  Summary s;
  if (const Json* f = rd.member(doc, "format", true, "summary")) {
    const std::string format = rd.string(*f, "format");
    if (format != kFormat) rd.fail("format '" + format + "' is not '" + std::string(kFormat) + "'");
  }
  const Json& robots = *rd.member(doc, "robots", true, "summary");
  if (!robots.is_array())
    rd.fail("'robots' must be an array, not " + std::string(robots.type_name()));
  for (const auto& r : robots) s.robots.push_back(rd.string(r, "robots[]"));
  if (const Json* v = rd.member(doc, "num_samples", true, "summary")) {
    const double ns = rd.number(*v, "num_samples");
    if (!(ns >= 0.0) || ns != std::floor(ns)) rd.fail("'num_samples' must be a count");
    s.num_samples = static_cast<std::size_t>(ns);
  }
  s.target_path_completed = rd.boolean(*rd.member(doc, "target_path_completed", true, "summary"),
                                       "target_path_completed");
  summary_numbers(s, rd.numbers(doc, "summary"));
  if (const Json* ev = rd.member(doc, "slam_evaluated", false, "summary")) {
    s.slam.evaluated = rd.boolean(*ev, "slam_evaluated");
  }
  if (s.slam.evaluated) slam_numbers(s.slam, rd.numbers(doc, "summary"));

  if (const Json* cfg = rd.member(doc, "config", false, "summary")) {
    rd.object(*cfg, "'config'");
    config_numbers(s.config, rd.numbers(*cfg, "config"));
    if (const Json* room = rd.member(*cfg, "room", false, "config"); room && !room->is_null()) {
      rd.object(*room, "'config.room'");
      s.config.has_room = true;
      auto room_number = [&](const char* key) {
        return rd.number(*rd.member(*room, key, true, "config.room"),
                         std::string("config.room.") + key);
      };
      s.config.room.x_min_m = room_number("x_min_m");
      s.config.room.x_max_m = room_number("x_max_m");
      s.config.room.y_min_m = room_number("y_min_m");
      s.config.room.y_max_m = room_number("y_max_m");
    }
    if (const Json* nb = rd.member(*cfg, "neighbour_of", false, "config")) {
      rd.object(*nb, "'config.neighbour_of'");
      for (const auto& [robot, neighbour] : nb->items()) {
        s.config.neighbour_of[robot] = rd.string(neighbour, "config.neighbour_of." + robot);
      }
    }
    if (const Json* fb = rd.member(*cfg, "closest_neighbour_fallback", false, "config")) {
      s.config.closest_neighbour_fallback = rd.boolean(*fb, "config.closest_neighbour_fallback");
    }
  }

  const Json& per_robot = *rd.member(doc, "per_robot", true, "summary");
  rd.object(per_robot, "'per_robot'");
  for (const auto& name : s.robots) {
    const std::string where = "per_robot." + name;
    const Json& r = *rd.member(per_robot, name, true, "per_robot");
    rd.object(r, "'" + where + "'");
    RobotSummary rs;
    rs.name = name;
    if (const Json* nb = rd.member(r, "neighbour", false, where)) {
      rs.neighbour = rd.string(*nb, where + ".neighbour");
    }
    robot_numbers(rs, rd.numbers(r, where));
    s.per_robot.push_back(std::move(rs));
    if (s.slam.evaluated) {
      SlamRobotSummary sr;
      sr.name = name;
      slam_robot_numbers(sr, rd.numbers(r, where));
      s.slam.per_robot.push_back(std::move(sr));
    }
  }
  if (const Json* events = rd.member(doc, "dropouts", false, "summary")) {
    if (!events->is_array())
      rd.fail("'dropouts' must be an array, not " + std::string(events->type_name()));
    for (const auto& je : *events) {
      rd.object(je, "'dropouts[]'");
      DropoutEvent e;
      e.robot = rd.string(*rd.member(je, "robot", true, "dropouts[]"), "dropouts[].robot");
      e.host = rd.string(*rd.member(je, "host", true, "dropouts[]"), "dropouts[].host");
      e.time_s = rd.number(*rd.member(je, "time_s", true, "dropouts[]"), "dropouts[].time_s");
      if (const Json* v = rd.member(je, "detected_s", false, "dropouts[]"))
        e.detected_s = rd.number(*v, "dropouts[].detected_s");
      if (const Json* v = rd.member(je, "rejoined_s", false, "dropouts[]"))
        e.rejoined_s = rd.number(*v, "dropouts[].rejoined_s");
      s.dropouts.push_back(std::move(e));
    }
  }
  if (const Json* v = rd.member(doc, "dropout_timeout_s", false, "summary"))
    s.dropout_timeout_s = rd.number(*v, "dropout_timeout_s");
  if (const Json* jt = rd.member(doc, "team", false, "summary")) {
    rd.object(*jt, "'team'");
    auto t = std::make_shared<Summary>();
    t->robots = s.robots;
    t->config = s.config;
    if (const Json* v = rd.member(*jt, "num_samples", false, "team")) {
      t->num_samples = static_cast<std::size_t>(std::max(0.0, rd.number(*v, "team.num_samples")));
    }
    if (const Json* v = rd.member(*jt, "target_path_completed", false, "team")) {
      t->target_path_completed = rd.boolean(*v, "team.target_path_completed");
    }
    summary_numbers(*t, rd.numbers(*jt, "team"));
    if (const Json* pr = rd.member(*jt, "per_robot", false, "team")) {
      rd.object(*pr, "'team.per_robot'");
      for (const auto& name : s.robots) {
        const std::string where = "team.per_robot." + name;
        const Json* r = rd.member(*pr, name, false, "team.per_robot");
        if (r == nullptr) continue;
        rd.object(*r, "'" + where + "'");
        RobotSummary rs;
        rs.name = name;
        if (const Json* nb = rd.member(*r, "neighbour", false, where))
          rs.neighbour = rd.string(*nb, where + ".neighbour");
        robot_numbers(rs, rd.numbers(*r, where));
        t->per_robot.push_back(std::move(rs));
      }
    }
    s.team = std::move(t);
  }
  return s;
}

Summary read_summary_json(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw FormatError(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_summary_json(ss.str(), path);
}

}  // namespace encircle::metrics
