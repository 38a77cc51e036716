#pragma once
/// @file
/// Scripted rendered scenarios for evaluating the CoSLAM front-end tracker (seed 000 §III-A.2,
/// Figs. 2–3) on simulation frames with per-pixel ground truth: world_sim drives the robots and
/// the target, sim_camera renders robot 0's camera at a fixed frame rate.
///
///  - kOrbit: one robot orbits the moving target (0.06 m/s on the seed 000 §IV-B rectangle) at
///    ~1.92 m and ~0.3 m/s (seed 000 §IV-B), so the target slides over the background and slowly
///    occludes it, as in Figs. 2–3.
///  - kStaticCrossing: the camera stands still while the target drives across its view at
///    1.92 m: the cleanest Fig. 2 case (only the target moves).
///  - kTwoRobots: two robots orbit the target on opposite sides (150° apart on the circle), so
///    each camera also sees the other robot (a second moving occluder) beside the target.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::tracker_eval {

/// Which scripted scenario to render.
enum class ScenarioKind {
  kOrbit,           ///< one robot orbiting the moving target
  kStaticCrossing,  ///< static camera, the target crossing its view
  kTwoRobots,       ///< two robots orbiting on opposite sides, seeing each other
};

/// Short name ("orbit", "static", "two_robots").
const char* to_string(ScenarioKind kind);
/// Parses a name of to_string(); nullopt for anything else.
std::optional<ScenarioKind> parse_scenario(const std::string& name);

/// Scenario options (SI units). Camera defaults are those of the sim_camera component
/// (simulation/sim_camera/src/sim_camera_component.cpp): MONO8, 1.5 DN noise, 10 ms exposure.
struct ScenarioOptions {
  ScenarioKind kind = ScenarioKind::kOrbit;
  int frames = 300;                ///< frames rendered (the first at t = 0)
  double fps = 30.0;               ///< frame rate, Hz
  int world_steps_per_frame = 10;  ///< world_sim steps between frames (step = 1 / (fps · this))
  std::uint64_t seed = 1;          ///< renderer noise seed (the scene's texture seed is separate)
  double target_speed_mps = 0.06;  ///< seed 000 §IV-B
  double robot_speed_mps = 0.3;    ///< orbit speed, seed 000 §IV-B ("around 0.3 m/s")
  double orbit_radius_m = 1.92;    ///< seed 000 §IV-B (eq. 3 with ratio 0.6)
  double two_robot_separation_rad = deg_to_rad(150.0);  ///< angle between the robots on the orbit
  /// Static crossing: where the target starts (x, m; it drives +x along y = 0, the camera
  /// stands at (0, -orbit_radius_m) looking +y at the origin).
  double crossing_start_x_m = -0.3;
  bool colour = false;            ///< BGR8 frames (the component's default is MONO8)
  double noise_sigma_dn = 1.5;    ///< sensor noise, grey levels
  double exposure_time_s = 0.01;  ///< motion blur exposure (0 = none)

  /// Throws encircle::InvalidArgument naming every broken field (scope "tracker_eval.scenario").
  void validate() const;
};

/// The scene options the scenarios render: the defaults without the ArUco boards (seed 000
/// §III-A.1: the tags are removed once CoSLAM is initialised; the evaluated runs come after).
sim_camera::SceneOptions scenario_scene_options(std::uint64_t texture_seed = 1);

/// One rendered frame of a scenario with the state it was rendered from.
struct ScenarioFrame {
  int index = 0;                    ///< 0, 1, ...
  Time time;                        ///< simulation time of the frame (= world now())
  sim_camera::RenderedFrame frame;  ///< robot 0's camera, with its ground-truth buffers
  sim_camera::FrameInputs inputs;   ///< target and other robots as rendered
  world_sim::GroundTruth truth;     ///< the world at `time`
};

/// A scenario: world, scripted robot commands and the renderer of robot 0's camera.
class RenderedScenario {
 public:
  /// Keeps a reference to `scene` (must outlive this). Throws encircle::InvalidArgument on bad
  /// options.
  RenderedScenario(const sim_camera::Scene& scene, const ScenarioOptions& options);
  ~RenderedScenario();
  RenderedScenario(const RenderedScenario&) = delete;
  RenderedScenario& operator=(const RenderedScenario&) = delete;

  /// Renders the next frame into `out`; false (out untouched) once options().frames were made.
  bool next(ScenarioFrame& out);

  const sim_camera::Renderer& renderer() const { return *renderer_; }
  const ScenarioOptions& options() const { return options_; }
  const world_sim::World& world() const { return *world_; }

 private:
  void command_robots();

  ScenarioOptions options_;
  std::unique_ptr<world_sim::World> world_;
  std::unique_ptr<sim_camera::Renderer> renderer_;
  int index_ = 0;
  std::optional<sim_camera::FrameInputs::Previous> previous_;
};

/// Unicycle command that keeps a robot on a counter-clockwise orbit of `radius_m` around the
/// target with its left-looking camera on it: heading along the tangent, turned inwards by the
/// radial error, feed-forward ω = v / R, plus the target's speed along the heading.
geometry::Twist2D orbit_command(const geometry::Pose2D& robot, const world_sim::TargetTruth& target,
                                double radius_m, double speed_mps);

}  // namespace encircle::tracker_eval
