// Each option rule has one owner: the options struct's validate() (encircle/core/check.hpp). The
// registry runs it after parsing, reports each broken rule at the manifest line of its key, and
// documents the rules validate() checks. This test walks every component type linked into
// `encircle`: its defaults (with the required parameters filled by the sample stated below) must
// pass; an out-of-range value of representative keys must be reported at that key's file:line.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "encircle/runtime/manifest.hpp"
#include "encircle/runtime/registry.hpp"

using namespace encircle::runtime;

namespace {

using Params = std::vector<std::pair<std::string, std::string>>;

/// A valid value for each parameter a type cannot do without (required, or needed by validate()).
const std::map<std::string, Params>& samples() {
  static const std::map<std::string, Params> s = {
      {"create_base", {{"robot", "r1"}, {"device", "/dev/ttyUSB0"}}},
      {"feature_tracker", {{"camera", "r1"}}},
      {"goto_controller", {{"robot", "r1"}}},
      {"mocap", {{"bodies", "[r1]"}}},
      {"nbv_planner", {{"rig", "stereo"}, {"robot", "r1"}}},
      {"orbit_controller", {{"robot", "r1"}}},
      {"pan_servo", {{"robot", "r1"}, {"device", "/dev/ttyACM0"}}},
      {"redis_bridge",
       {{"to_redis", "[{topic: rt/r1/pose, type: geometry_msgs/msg/PoseStamped}]"}}},
      {"sim_camera", {{"robot", "r1"}}},
      {"stereo_camera",
       {{"calibration_dir", "calibration/rig"}}},  // read in on_configure, not here
      {"stereo_metrics",
       {{"rig", "stereo"}, {"targets", "[[1.0, 0.0, 0.5]]"}, {"target_ids", "[ball/red]"}}},
      {"sim_stereo_camera", {{"rig", "stereo"}, {"balls", "[[1.0, 0.0, 0.5]]"}}},
      {"stereo_projector", {{"targets", "[[1.0, 0.0, 0.5]]"}}},
  };
  return s;
}

Params sample(const std::string& type) {
  const auto it = samples().find(type);
  return it == samples().end() ? Params{} : it->second;
}

constexpr int kFirstParamLine = 8;  // see manifest()

/// A manifest with one component of `type`, one parameter per line from kFirstParamLine on.
std::string manifest(const std::string& type, const Params& params) {
  std::string m =
      "system: options\ndomain: 1\nhosts:\n  h:\n    components:\n      - type: " + type + "\n";
  if (params.empty()) return m;
  m += "        params:\n";
  for (const auto& [k, v] : params) m += "          " + k + ": " + v + "\n";
  return m;
}

std::vector<Diagnostic> problems(const std::string& type, const Params& params) {
  try {
    validate(load_manifest_string(manifest(type, params), "options.yaml"), component_registry());
    return {};
  } catch (const ConfigurationError& e) {
    return e.diagnostics();
  }
}

std::string all(const std::vector<Diagnostic>& d) {
  std::string s;
  for (const auto& x : d) s += x.str() + "\n";
  return s;
}

}  // namespace

TEST(OptionRules, EveryTypeWithRequiredParametersHasASample) {
  ASSERT_GE(component_registry().types().size(), 15u);
  for (const auto& [name, t] : component_registry().types()) {
    for (const auto& f : t.fields) {
      if (!f.spec.required) continue;
      bool given = false;
      for (const auto& [k, v] : sample(name)) given = given || k == f.spec.name;
      EXPECT_TRUE(given) << name << "." << f.spec.name
                         << " is required: add a valid value to samples()";
    }
  }
}

TEST(OptionRules, EveryTypesDefaultsPassValidate) {
  for (const auto& [name, t] : component_registry().types()) {
    EXPECT_EQ(all(problems(name, sample(name))), "") << name;
  }
}

TEST(OptionRules, EveryValidatedAsNameIsARuleOfValidate) {
  // A parameter that says validate() knows it by another name must find a rule under that name
  // (checked on the defaults), or the name is stale and its errors would land on the params block.
  // Rules checked per element of a list that is empty by default are not seen on the defaults;
  // ABrokenRuleIsReportedAtItsKeysLine breaks them instead.
  const std::set<std::string> per_element = {"world_sim.holonomic", "world_sim.pan"};
  int aliases = 0;
  for (const auto& [name, t] : component_registry().types()) {
    for (const auto& f : t.fields) {
      if (per_element.count(name + "." + f.spec.name)) continue;
      for (const auto& alias : f.validated_as) {
        ++aliases;
        bool found = false;
        for (const auto& r : t.option_rules)
          found = found || Registry::field_of_option(t.fields, r.option()) == &f;
        EXPECT_TRUE(found) << name << "." << f.spec.name << " validated_as '" << alias
                           << "': no rule of validate()";
      }
    }
  }
  EXPECT_GE(aliases, 30);
}

TEST(OptionRules, ABrokenRuleIsReportedAtItsKeysLine) {
  struct Case {
    std::string type, key, value, message;
  };
  const std::vector<Case> cases = {
      {"goto_controller", "speed_mps", "-1", "goto_controller.speed_mps = -1: must be > 0"},
      {"goto_controller", "align_tolerance_rad", "2",
       "goto_controller.align_tolerance_rad = 2: must be <= pi/2 (1.5"},
      {"camera", "jpeg_quality", "0", "camera.jpeg_quality = 0: must be in [1, 100]"},
      {"camera", "fps", "2000", "camera.source.fps = 2000: must be in [0, 1000]"},
      {"sync", "queue_size", "0", "sync.queue_size = 0: must be in [1, 1000]"},
      {"create_base", "max_wheel_speed_mps", "0.6",
       "create_base.max_wheel_speed_mps = 0.6: must be <= 0.5"},
      {"pan_servo", "baud", "1234", "pan_servo.baud: must be one of 1200"},
      // validated_as: a parameter in degrees whose rule validate() states in radians
      {"orbit_controller", "fov_margin_deg", "80", "orbit_controller.fov_margin_rad = 1.39626"},
      {"orbit_controller", "yaw_kp", "-1", "orbit_controller.yaw_pid.kp = -1: must be >= 0"},
      // the longest name wins: holonomic.max_speed_mps is holonomic_speed_mps, not max_speed_mps
      {"world_sim", "holonomic_speed_mps", "-1",
       "world_sim.holonomic.max_speed_mps = -1: must be > 0"},
      {"world_sim", "max_speed_mps", "-1", "world_sim.limits.max_speed_mps = -1: must be > 0"},
      {"nbv_planner", "ball_sigma_px", "-1",
       "stereo_rig.detection.ball.sigma_px = -1: must be >= 0"},
      {"stereo_target", "focal_sigma_px", "-1",
       "stereo_target.covariance.calibration.focal_sigma_px = -1"},
      {"target_estimator", "height_percentile", "0.2",
       "target_estimator.height_percentile = 0.2: must be in"},
      {"metrics", "neighbour_angle_deg", "200", "metrics.desired_neighbour_angle_rad = 3.49066"},
      {"world_sim", "holonomic", "[nobody]",
       "world_sim.holonomic_robots: each must be one of robot_names (not 'nobody')"},
      {"world_sim", "pan", "[nobody]",
       "world_sim.pan_robots: each must be one of robot_names (not 'nobody')"},
      {"world_sim", "pan_max_deg", "-200", "world_sim.pan.max_angle_rad: must be > min_angle_rad"},
      // a rule against another option names it, and the message adds the values
      {"orbit_controller", "recovery_speed_mps", "5",
       "orbit_controller.recovery_speed_mps = 5: must be <= max_speed_mps (0."},
      {"orbit_controller", "neighbour", "r9",
       "orbit_controller.neighbour: must be empty or one of neighbours ('r9' is not)"},
      {"world_sim", "robots", "[r1, r1]",
       "world_sim.robot_names: no name may appear twice (repeated: 'r1')"},
      {"stereo_target", "pose_offset", "[0.1, 0.2]",
       "stereo_target.pose_offset: must be empty or [x, y, z, roll, pitch, yaw] (m, rad) (has 2 "
       "values)"},
      {"stereo_projector", "target_ids", "[a, b]",
       "stereo_projector.target_ids: must be empty (target/<i>) or give one id per target (2 ids "
       "for 1 targets)"},
      {"stereo_projector", "rig_offset", "[1, 2, 3]",
       "stereo_projector.rig_offset: must be empty or [x, y, z, roll, pitch, yaw] (m, rad) (has 3 "
       "values)"},
      // coslam's settings are checked at the manifest (CoSlamOptions::validate_settings), not
      // when the last camera_info arrives; its tracker's ranges are TrackerOptions'
      {"coslam", "num_threads", "0", "coslam.num_threads = 0: must be >= 1"},
      {"coslam", "pixel_sigma_px", "0", "coslam.pixel_sigma_px = 0: must be > 0"},
      {"coslam", "camera_height_m", "0", "coslam.scale.camera_height_m = 0: must be > 0"},
      {"coslam", "max_features", "20", "coslam.tracker.max_features = 20: must be >= 30"},
      {"coslam", "max_features", "100001",
       "feature_tracker.max_features = 100001: must be in [1, 100000]"},
      {"coslam", "recheck_interval_frames", "-1",
       "feature_tracker.recheck_interval_frames = -1: must be >= 0"},
      // 255 cannot find a FAST corner on 8-bit grey levels (TrackerOptions::validate)
      {"feature_tracker", "fast_threshold", "255",
       "feature_tracker.fast_threshold = 255: must be in [1, 254]"},
      {"feature_tracker", "lk_window_px", "2", "feature_tracker.lk_window_px = 2: must be in"},
      {"feature_tracker", "brief_max_hamming", "300",
       "feature_tracker.brief_max_hamming = 300: must be in [0, 256]"},
      // the renderer's rules, through the one rendering declaration both sim cameras use
      {"sim_stereo_camera", "jpeg_quality", "0",
       "sim_camera.renderer.jpeg_quality = 0: must be in [1, 100]"},
      // (0 would break three rules: the renderer's range, the camera model's > 0 and its principal
      // point, which the rig puts at the image centre)
      {"sim_stereo_camera", "width_px", "9000",
       "sim_camera.renderer.camera.width_px = 9000: must be in [1, 8192]"},
      {"sim_stereo_camera", "ball_diameter_m", "1",
       "sim_stereo_camera.ball_diameter_m = 1: must be in [0.005, 0.5]"},
      {"sim_camera", "noise_sigma_dn", "30",
       "sim_camera.renderer.noise_sigma_dn = 30: must be in [0, 25]"},
      // the camera core's rules, through the one source declaration camera and stereo_camera use
      {"stereo_camera", "fps", "2000", "camera.source.fps = 2000: must be in [0, 1000]"},
      {"stereo_camera", "reconnect_period_s", "0", "camera.reconnect_period_s = 0: must be > 0"},
      {"stereo_camera", "right_device", "0",
       "stereo_camera.right_device: must not be the left camera's device"},
      // Params::validate and the rig geometry own these (the declarations have no rule)
      {"stereo_metrics", "truth", "bogus", "stereo_metrics.truth: must be params or topic"},
      {"stereo_metrics", "f_px", "0", "stereo.f_px = 0: must be > 0"},
      {"sim_stereo_camera", "ball_bgr", "[[0, 0, 300]]",
       "sim_stereo_camera.ball_bgr: each must be [b, g, r] in 0..255 (not entry 0)"},
  };
  for (const auto& c : cases) {
    Params p = sample(c.type);
    p.emplace_back(c.key, c.value);
    const int line = kFirstParamLine + static_cast<int>(p.size()) - 1;
    const auto d = problems(c.type, p);
    ASSERT_EQ(d.size(), 1u) << c.type << "." << c.key << ":\n" << all(d);
    EXPECT_EQ(d[0].file, "options.yaml") << all(d);
    EXPECT_EQ(d[0].line, line) << c.type << "." << c.key << ": " << all(d);
    EXPECT_NE(d[0].message.find(c.message), std::string::npos) << all(d);
    EXPECT_EQ(d[0].message.rfind(c.type + ": ", 0), 0u) << all(d);
  }
}

TEST(OptionRules, ADefaultThatBreaksARuleIsReportedAtTheParamsBlock) {
  // stop_radius_m given above resume_radius_m's default (0.03): the broken rule is
  // resume_radius_m's, whose key is not in the manifest.
  const auto d = problems("goto_controller", {{"robot", "r1"}, {"stop_radius_m", "0.05"}});
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].line, kFirstParamLine) << all(d);  // the params map (its first entry)
  EXPECT_NE(d[0].message.find("goto_controller.resume_radius_m: must be > stop_radius_m"),
            std::string::npos)
      << all(d);
  EXPECT_NE(d[0].message.find("the default of 'resume_radius_m', not given here"),
            std::string::npos)
      << all(d);
}

TEST(OptionRules, FeatureTrackerPackedSetsNeedReChecksAndMarkersNeedPacked) {
  // The packed track set carries the descriptors of re-checks (issue 16): without re-checks a
  // track whose birth set was lost would never get a descriptor back.
  auto d = problems("feature_tracker",
                    {{"camera", "r1"}, {"packed", "true"}, {"recheck_interval_frames", "0"}});
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].line, kFirstParamLine + 2) << all(d);
  EXPECT_NE(d[0].message.find("feature_tracker.recheck_interval_frames: must be > 0 with packed"),
            std::string::npos)
      << all(d);
  // AR-tag corners travel only in packed sets.
  d = problems("feature_tracker", {{"camera", "r1"}, {"markers", "true"}});
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].line, kFirstParamLine + 1) << all(d);
  EXPECT_NE(d[0].message.find("feature_tracker.markers: needs packed: true"), std::string::npos)
      << all(d);
  // Both together are fine.
  EXPECT_TRUE(
      problems("feature_tracker", {{"camera", "r1"}, {"packed", "true"}, {"markers", "true"}})
          .empty());
}

TEST(OptionRules, ParsingAndValidateProblemsAreReportedTogether) {
  // An unparsable value (its default stands in and is not judged again) and a broken rule.
  const auto d =
      problems("goto_controller", {{"robot", "r1"}, {"rate_hz", "fast"}, {"speed_mps", "0"}});
  ASSERT_EQ(d.size(), 2u) << all(d);
  EXPECT_EQ(d[0].line, kFirstParamLine + 1);
  EXPECT_NE(d[0].message.find("expected a number"), std::string::npos) << all(d);
  EXPECT_EQ(d[1].line, kFirstParamLine + 2);
  EXPECT_NE(d[1].message.find("goto_controller.speed_mps = 0: must be > 0"), std::string::npos)
      << all(d);
}

TEST(OptionRules, DescribeShowsTheRulesValidateChecks) {
  auto rule = [](const std::string& type, const std::string& param) {
    for (const auto& p : component_registry().find(type)->describe()) {
      if (p.name == param) return p.rule;
    }
    return std::string("(no parameter ") + param + ")";
  };
  EXPECT_EQ(rule("goto_controller", "speed_mps"), "> 0");
  EXPECT_EQ(rule("goto_controller", "law"), "one of potential_field, rotate_translate_rotate");
  EXPECT_EQ(rule("camera", "jpeg_quality"), "in [1, 100]");
  EXPECT_EQ(rule("camera", "source"), "one of device, video, folder");
  EXPECT_EQ(rule("sync", "queue_size"), "in [1, 1000]");
  EXPECT_EQ(rule("world_sim", "max_speed_mps"), "> 0");
  EXPECT_EQ(rule("world_sim", "holonomic_speed_mps"), "max_speed_mps > 0");
  EXPECT_EQ(rule("world_sim", "step_s"), "in (0, 0.1]");
  // A rule's text does not depend on the values it was recorded on (the defaults): a bound that
  // is another option or derived from the options is named (OptionChecker's NamedBound), what
  // broke a rule in words is said only when it broke.
  EXPECT_EQ(rule("orbit_controller", "fov_margin_deg"),
            "fov_margin_rad >= 0; fov_margin_rad < half the camera's horizontal field of view");
  EXPECT_EQ(rule("orbit_controller", "neighbour"), "must be empty or one of neighbours");
  EXPECT_EQ(rule("orbit_controller", "recovery_speed_mps"), ">= 0; <= max_speed_mps");
  EXPECT_EQ(rule("orbit_controller", "neighbour_angle_deg"),
            "neighbour_angle_rad > 0; neighbour_angle_rad < pi");
  EXPECT_EQ(rule("stereo_target", "source"),
            "one of images, observations; must be images or observations");
  EXPECT_EQ(rule("stereo_target", "pose_offset"),
            "must be empty or [x, y, z, roll, pitch, yaw] (m, rad)");
  EXPECT_EQ(rule("stereo_target", "ball_hsv").find("entries for"), std::string::npos);
  EXPECT_EQ(rule("stereo_target", "ball_hsv").find("entry 0"), std::string::npos);
  EXPECT_EQ(rule("stereo_target", "marker_dictionary"),
            "must name a cv::aruco predefined dictionary (e.g. DICT_4X4_50)");
  EXPECT_EQ(rule("stereo_projector", "target_ids"),
            "must be empty (target/<i>) or give one id per target; no id may be empty; no id may "
            "appear twice");
  EXPECT_EQ(rule("stereo_projector", "rig_offset"),
            "must be empty or [x, y, z, roll, pitch, yaw] (m, rad)");
  EXPECT_EQ(rule("world_sim", "robots").find("'r1'"), std::string::npos);
  EXPECT_NE(rule("world_sim", "robots").find("robot_names no name may appear twice"),
            std::string::npos);
  EXPECT_EQ(rule("world_sim", "initial_poses").find(" for "), std::string::npos);
  EXPECT_EQ(rule("sim_stereo_camera", "ball_ids"), "one id per ball");
  EXPECT_EQ(rule("sim_stereo_camera", "ball_bgr"),
            "one [b, g, r] per ball; each must be [b, g, r] in 0..255");
  EXPECT_EQ(rule("stereo_metrics", "truth"), "must be params or topic");
  EXPECT_EQ(rule("coslam", "markers").find("marker 0"), std::string::npos);
  EXPECT_NE(rule("coslam", "markers").find("every corner must be finite"), std::string::npos);
  EXPECT_EQ(rule("pan_servo", "baud"),
            "must be one of 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400");
}
