# Issue 11's realistic run (seed 001 §7-13): the stereo rig (640x480, f = 700 px, b = 0.20 m) on
# world_sim's pan joint on an iRobot Create, looking at three coloured 40 mm table-tennis balls and
# two ArUco markers (0.10 m) standing on thin posts in the textured room. sim_stereo_camera
# renders the rectified pair (sensor noise 1.5 DN, JPEG 90) and publishes camera_info with a
# calibration error (f +0.3 px, cx +0.3 px, cy -0.2 px, baseline +0.1 mm against the rendering);
# world_sim's mocap gives the rig pose with noise (1 mm, 0.05 deg per axis); stereo_target
# detects the balls (HSV + Hough) and markers (ArUco) in the pixels and triangulates them with
# the full covariance (detection + pose + calibration, the fix of seed 001 §13's spike);
# nbv_planner fuses per target and plans the next view (base create_pan), goto_controller drives
# the Create there while the pan joint points the rig. The run ends after 30 views (or no
# feasible descent in 3 views in a row); stereo_metrics writes summary.json from the world's
# true targets (rt/sim/r1/targets_truth).
# The spike, for comparison: the same run with seed 001's quantization-only covariance,
#   encircle launch deployment/sim-stereo-nbv-create.yaml --all --run-dir D \
#     --set sim.triangulation.ball_detection_sigma_px=0.288675 \
#     --set sim.triangulation.marker_detection_sigma_px=0.288675 \
#     --set sim.triangulation.ball_detection_correlation=0 \
#     --set sim.triangulation.marker_detection_correlation=0 \
#     --set sim.triangulation.use_pose_covariance=false \
#     --set sim.triangulation.focal_sigma_px=0 --set sim.triangulation.baseline_sigma_m=0 \
#     --set sim.triangulation.principal_point_sigma_px=0 \
#     --set sim.nbv.focal_sigma_px=0 --set sim.nbv.baseline_sigma_m=0 \
#     --set sim.nbv.principal_point_sigma_px=0
# (docs/results.md "The realistic run on the Create").
# Projected targets instead of images: deployment/sim-stereo-nbv-create-projected.yaml.
system: sim-stereo-nbv-create
domain: 25                          # its own: stereo-rig.yaml (the real rig) is on 22
clock:
  mode: lockstep
  step: 10ms
  rate: 0
  master: sim
hosts:
  sim:
    components:
      - type: world_sim
        name: world
        params:
          robots: [r1]
          target_path: stationary
          stop_when_path_completed: false
          pan: [r1]
          initial_poses: [[0.0, 0.0, 0.0]]   # the Create at the origin heading +x
          camera_yaw_offset_deg: 0            # pan 0: the rig looks along the heading; 0.45 m up
          pan_rate_deg_s: 90
          pan_accel_deg_s2: 360
          reference: false
          mocap: true                         # the rig pose on rt/r1/camera/pose, with noise
          mocap_period_s: 0.01
          mocap_position_sigma_m: 0.001
          mocap_angle_sigma_deg: 0.05
          truth_period_s: 0.01
          seed: 1
      - type: sim_stereo_camera
        name: rig
        params:
          rig: r1
          fps: 10
          f_px: 700
          baseline_m: 0.2
          jpeg_quality: 90
          noise_sigma_dn: 1.5
          balls: [[3.0, 0.3, 0.5], [3.3, -0.3, 0.7], [2.8, 0.0, 0.3]]
          ball_ids: [ball/red, ball/green, ball/blue]
          markers: [[0, 3.2, 0.65, 0.45, 180, 0.10], [1, 3.1, -0.65, 0.35, 180, 0.10]]
          info_focal_error_px: 0.3
          info_cx_error_px: 0.3
          info_cy_error_px: -0.2
          info_baseline_error_m: 0.0001
          seed: 1
      - type: stereo_target
        name: triangulation
        params:
          rig: r1
          source: images
          pose: rt/r1/camera/pose
          marker_ids: [0, 1]
          marker_side_m: 0.10
          focal_sigma_px: 0.3
          principal_point_sigma_px: 0.3
          baseline_sigma_m: 0.0001
      - type: nbv_planner
        name: nbv
        params:
          rig: r1
          robot: r1
          base: create_pan
          mount_yaw_deg: 0
          mount_height_m: 0.45
          step_m: 0.3
          min_step_m: 0.05                  # > goto's stop radius and the arrive tolerance
          slide_when_blocked: true          # the field of view of the group bounds the range
          margin_px: 30                     # > the pan's tracking error at arrive_yaw_deg (2 deg)
          min_range_m: 0.6
          max_iterations: 30
          min_height_m: 0.25
          max_height_m: 1.9
          quantization_sigma_px: 0
          ball_sigma_px: 0.10
          marker_sigma_px: 0.07
          marker_size_m: 0.10
          pose_position_sigma_m: 0.001
          pose_orientation_sigma_deg: 0.05
          focal_sigma_px: 0.3               # the triangulation's calibration σ: one error common
          principal_point_sigma_px: 0.3     # to every view, fused as such (calibration_fusion:
          baseline_sigma_m: 0.0001          # consider)
          room: [-3.5, 6.5, -3.5, 4.5]     # world_sim's room
      - type: goto_controller
        name: drive
        params:
          robot: r1
          align_yaw: false
          speed_mps: 0.3
          stop_radius_m: 0.01
          # The pan points the rig while the base moves: turn in place, then drive straight (the
          # chord between two feasible views; the potential field's arc cuts closer to the group
          # than either view, where it no longer fits the images), in reverse when that keeps the
          # heading within 90 deg of the planned look (the pan then stays within +-90 deg, away
          # from its +-180 deg limit, where it unwinds a full turn), and no faster than the pan
          # follows: its lag at a turn rate w is about w^2 / (2 x 360 deg/s^2), 1.1 deg at
          # 0.5 rad/s, under the 30 px margin (2.5 deg); 4.6 deg at 1.0 rad/s.
          law: rotate_translate_rotate
          reverse_when_behind: true
          drive_heading_from_goal: true
          max_omega_rad_s: 0.5
      - type: stereo_metrics
        name: metrics
        params: {rig: r1, truth: topic}
