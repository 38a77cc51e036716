# Distributed CoSLAM (issue 16): sim-two-robots-coslam.yaml with the front-end on the robots.
# Each robot host runs feature_tracker on its camera's images and sends packed track sets
# (feature_tracker/track_set.hpp: ~10 B a track + descriptors of births and re-checks + AR-tag
# corners until the base reports initialised); the base's sync pairs track sets and coslam maps
# from them (input: track_sets), never decoding an image. Everything else is unchanged:
# rendered cameras -> feature_tracker -> sync -> coslam ->
# target_estimator -> orbit controllers -> simulated robots. No ground truth anywhere in the loop:
# world_sim's reference source is off; only sim_camera (to render) and metrics (to judge) read
# ground truth. The AR tags stand until t = 8 s (initialisation), then they are removed.
system: sim-two-robots-coslam-distributed
domain: 26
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
          robots: [r1, r2]
          truth_period_s: 0.01        # cameras capture at ground-truth instants
          reference: false            # CoSLAM, not ground truth, publishes poses and points
          target_start_delay_s: 5     # the target waits while CoSLAM initialises
          look_at: [0.95, 0.5]        # start facing the AR tags (seed 000: "all cameras look at the same scene")
          seed: 1
      - type: sim_camera
        name: r1_camera
        params: {robot: r1, seed: 11, markers_removed_at_s: 8}
      - type: sim_camera
        name: r2_camera
        params: {robot: r2, seed: 12, markers_removed_at_s: 8}
  base:
    components:
      - type: sync
        name: sync
        params:
          cameras: [r1, r2]
          input: tracks               # pair the robots' track sets (rt/<r>/camera/track_set)
          inter_message_lower_bound_s: 0.025
      - type: coslam
        name: coslam
        params:
          cameras: [r1, r2]
          input: track_sets           # map from rt/slam/track_set, not from images
          synchronous_ba: true        # deterministic runs; real time uses the worker thread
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
      - type: feature_tracker
        name: r1_tracker
        params: {camera: r1, packed: true, markers: true}
      - type: orbit_controller
        name: r1_controller
        params: {robot: r1, neighbours: [r2], neighbour: r2}
  r2:
    components:
      - type: feature_tracker
        name: r2_tracker
        params: {camera: r2, packed: true, markers: true}
      - type: orbit_controller
        name: r2_controller
        params: {robot: r2, neighbours: [r1], neighbour: r1}
