# Issue 11's realistic run on the Create WITHOUT a pan servo (seed 001 §12's first attempt, for
# comparison with sim-stereo-nbv-create.yaml): the same world, rendered stereo pair, detection,
# noise and planner, but the rig is fixed to the base looking along its heading (world_sim without
# a pan joint, camera_yaw_offset_deg 0), so nbv_planner (base: create) sends the view's position
# AND the heading that points the rig along the planned look, and goto_controller realises it by
# rotate-translate-rotate ("rotate the Create to face the next desired position, move directly
# towards that position, and then rotate back"): the targets leave the images while the base
# faces its next position. Views are fused only at the planned pose (2 cm, 2 deg), as with the
# pan. Figures beside the pan run's: docs/results.md "The realistic run on the Create".
system: sim-stereo-nbv-create-nopan
domain: 23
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
          initial_poses: [[0.0, 0.0, 0.0]]   # the Create at the origin heading +x
          camera_yaw_offset_deg: 0            # the rig looks along the heading; 0.45 m up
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
          base: create                      # position + heading (the fixed rig's look)
          mount_yaw_deg: 0
          mount_height_m: 0.45
          step_m: 0.3
          min_step_m: 0.05                  # > goto's stop radius and the arrive tolerance
          slide_when_blocked: true          # the field of view of the group bounds the range
          margin_px: 30                     # as the pan run (the same views are feasible)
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
        params: {robot: r1, law: rotate_translate_rotate, align_yaw: true, speed_mps: 0.3,
                 stop_radius_m: 0.01, yaw_tolerance_rad: 0.01}
      - type: stereo_metrics
        name: metrics
        params: {rig: r1, truth: topic}
