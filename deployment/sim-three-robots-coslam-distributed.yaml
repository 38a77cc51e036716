# Distributed CoSLAM with three robots (issue 16): sim-three-robots-coslam.yaml with the
# front-end on the robots, as sim-two-robots-coslam-distributed.yaml: feature_tracker (packed
# track sets, AR-tag corners until the base is initialised) on each robot host, sync pairing
# track sets (input: tracks), coslam mapping from them without images (input: track_sets).
# The centralised original: the closed loop on SLAM alone with three robots (seed 000 §IV: "two
# or three robots"): rendered cameras -> sync -> coslam -> target_estimator -> orbit
# controllers -> simulated robots, no ground truth in the loop (world_sim's reference source is
# off; only sim_camera, to render, and metrics, to judge, read ground truth). Each robot keeps 30° to its closest
# neighbour (chosen dynamically, seed 000 §III-B.3). The AR tags stand until t = 8 s.
# The controllers' FOV clamp keeps 14° (not 10°) inside the view's edge: the target is acquired
# (1.5 s window) when it has walked to the edge of r1's view, r1 stands inside the orbit distance
# and drives outward with the target at the clamp, and the margin must hold the target's
# half-width at 1.45 m (8°) plus the SLAM estimate's error there (0.1 m, 4°); with 10° only one
# camera saw the whole target from 9.53 to 10.90 s (docs/results.md, issue 15).
system: sim-three-robots-coslam-distributed
domain: 27
clock:
  mode: lockstep
  step: 10ms
  rate: 0
  master: sim
  tick_timeout: 120s
hosts:
  sim:
    components:
      - type: world_sim
        name: world
        params:
          robots: [r1, r2, r3]
          truth_period_s: 0.01        # cameras capture at ground-truth instants
          reference: false            # CoSLAM, not ground truth, publishes poses and points
          target_start_delay_s: 5     # the target waits while CoSLAM initialises
          look_at: [0.95, 0.5]        # all cameras start on the AR tags
          seed: 1
      - type: sim_camera
        name: r1_camera
        params: {robot: r1, seed: 11, markers_removed_at_s: 8}
      - type: sim_camera
        name: r2_camera
        params: {robot: r2, seed: 12, markers_removed_at_s: 8}
      - type: sim_camera
        name: r3_camera
        params: {robot: r3, seed: 13, markers_removed_at_s: 8}
  base:
    components:
      - type: sync
        name: sync
        params:
          cameras: [r1, r2, r3]
          input: tracks               # pair the robots' track sets (rt/<r>/camera/track_set)
          inter_message_lower_bound_s: 0.025
      - type: coslam
        name: coslam
        params:
          cameras: [r1, r2, r3]
          input: track_sets           # map from rt/slam/track_set, not from images
          synchronous_ba: true        # deterministic runs; real time uses the worker thread
          scale_signal: camera_height # scale-drift correction: known camera height over the floor plane
      - type: target_estimator
        name: target_estimator
        params:
          robots: [r1, r2, r3]
          surface_offset_m: 0.13
          acquire_window_s: 1.5       # acquire a separated cluster moving consistently for 1.5 s, not a point count
      - type: metrics
        name: metrics
        params:
          robots: [r1, r2, r3]
  r1:
    components:
      - type: feature_tracker
        name: r1_tracker
        params: {camera: r1, packed: true, markers: true}
      - type: orbit_controller
        name: r1_controller
        params: {robot: r1, neighbours: [r2, r3], fov_margin_deg: 14}
  r2:
    components:
      - type: feature_tracker
        name: r2_tracker
        params: {camera: r2, packed: true, markers: true}
      - type: orbit_controller
        name: r2_controller
        params: {robot: r2, neighbours: [r1, r3], fov_margin_deg: 14}
  r3:
    components:
      - type: feature_tracker
        name: r3_tracker
        params: {camera: r3, packed: true, markers: true}
      - type: orbit_controller
        name: r3_controller
        params: {robot: r3, neighbours: [r1, r2], fov_margin_deg: 14}
