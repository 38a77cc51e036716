# Seed 001 §11's simulation: a holonomic camera carrying a stereo rig (640x480, f = 700 px,
# b = 0.20 m) and three static targets; the observations are the true targets projected into the
# rectified pair and rounded to pixel centres (quantization only, stereo_projector), triangulated
# with the stereo model by stereo_target, fused per target and followed by the next best view
# (nbv_planner), which world_sim's holonomic body realises. The run ends when the NBV loop does
# (30 views, or no feasible descent in 3 views in a row); stereo_metrics writes summary.json.
# One target: deployment/sim-stereo-nbv-1.yaml.
system: sim-stereo-nbv
domain: 18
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
          holonomic: [r1]
          initial_poses: [[0.0, 0.0, 0.0]]   # the body at the origin heading +x
          camera_yaw_offset_deg: 0            # the rig looks along the heading; 0.45 m up
          holonomic_speed_mps: 0.5
          holonomic_yaw_rate_deg_s: 60
          min_lift_m: -0.25
          max_lift_m: 1.5
          reference: false
          mocap: true                         # exact rig pose on rt/r1/camera/pose
          mocap_period_s: 0.01
          truth_period_s: 0.01
          seed: 1
      - type: stereo_projector
        name: projector
        params:
          rig: r1
          targets: [[3.0, 0.3, 0.5], [3.3, -0.3, 0.7], [2.8, 0.0, 0.3]]
          target_ids: [ball/red, ball/green, ball/blue]
          period_s: 0.1
          f_px: 700
          baseline_m: 0.2
      - type: stereo_target
        name: triangulation
        params: {rig: r1, source: observations, pose: rt/r1/camera/pose}
      - type: nbv_planner
        name: nbv
        params:
          rig: r1
          robot: r1
          base: holonomic
          mount_yaw_deg: 0
          mount_height_m: 0.45
          step_m: 0.3
          min_range_m: 0.6
          max_iterations: 30
          min_height_m: 0.25
          max_height_m: 1.9
          room: [-3.5, 6.5, -3.5, 4.5]     # world_sim's room
      - type: stereo_metrics
        name: metrics
        params:
          rig: r1
          goals: quantization               # seed 001 §11: sub-mm within 20 views
          targets: [[3.0, 0.3, 0.5], [3.3, -0.3, 0.7], [2.8, 0.0, 0.3]]
          target_ids: [ball/red, ball/green, ball/blue]
