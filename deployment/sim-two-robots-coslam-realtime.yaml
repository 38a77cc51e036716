# The closed loop on SLAM alone in real time: sim-two-robots-coslam.yaml on the wall clock, with
# the bundle adjustment on its worker thread, as the robots would run it. Not deterministic: the
# components run when their inputs arrive. Measured on 2 cores (docs/results.md, "Wall clock").
#
# The closed loop on SLAM alone (seed 000 §III-A + §III-B): rendered cameras -> sync -> coslam ->
# target_estimator -> orbit controllers -> simulated robots. No ground truth anywhere in the loop:
# world_sim's reference source is off; only sim_camera (to render) and metrics (to judge) read
# ground truth. The AR tags stand until t = 3 s (initialisation is at the first frame set), then they
# are removed: before the target starts (5 s) and before the robots can start moving.
system: sim-two-robots-coslam-realtime
domain: 17
clock:
  mode: wall
hosts:
  sim:
    components:
      - type: world_sim
        name: world
        params:
          robots: [r1, r2]
          truth_period_s: 0.01        # cameras capture at ground-truth instants
          reference: false            # CoSLAM, not ground truth, publishes poses and points
          target_start_delay_s: 5     # the target waits while CoSLAM initialises
          look_at: [0.95, 0.5]        # start facing the AR tags (seed 000: "all cameras look at the same scene")
          seed: 1
      - type: sim_camera
        name: r1_camera
        params: {robot: r1, seed: 11, markers_removed_at_s: 3}
      - type: sim_camera
        name: r2_camera
        params: {robot: r2, seed: 12, markers_removed_at_s: 3}
  base:
    components:
      - type: sync
        name: sync
        params:
          cameras: [r1, r2]
          inter_message_lower_bound_s: 0.025
      - type: coslam
        name: coslam
        params:
          cameras: [r1, r2]
          synchronous_ba: false       # BA on its worker thread: tracking never waits for it
          scale_signal: camera_height # scale-drift correction: known camera height over the floor plane
      - type: target_estimator
        name: target_estimator
        params:
          robots: [r1, r2]
          surface_offset_m: 0.13
          acquire_window_s: 1.5       # acquire a separated cluster moving consistently for 1.5 s, not a point count
      - type: metrics
        name: metrics
        params:
          robots: [r1, r2]
          neighbours: [r2, r1]
  r1:
    components:
      - type: orbit_controller
        name: r1_controller
        params: {robot: r1, neighbours: [r2], neighbour: r2}
  r2:
    components:
      - type: orbit_controller
        name: r2_controller
        params: {robot: r2, neighbours: [r1], neighbour: r1}
