# The paper's two-robot run with rendered cameras (issue "Imaging pipeline"): each robot's camera
# is simulated (textured room, target, AR tags removed after initialisation), images are JPEG-
# compressed and published like a real camera's, and the base station's sync component builds
# frame sets for CoSLAM. Until CoSLAM closes the loop, the orbit still runs on world_sim's
# reference poses and dynamic points.
system: sim-two-robots-rendered
domain: 14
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
          robots: [r1, r2]
          truth_period_s: 0.01        # cameras capture at ground-truth instants
          seed: 1
      - type: sim_camera
        name: r1_camera
        params: {robot: r1, seed: 11, markers_removed_at_s: 5}
      - type: sim_camera
        name: r2_camera
        params: {robot: r2, seed: 12, markers_removed_at_s: 5}
  base:
    components:
      - type: sync
        name: sync
        params:
          cameras: [r1, r2]
          inter_message_lower_bound_s: 0.025   # ~0.8 frame period: publish without waiting a frame
      - type: target_estimator
        name: target_estimator
        params:
          robots: [r1, r2]            # camera positions for the visible-surface bias correction
          surface_offset_m: 0.13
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
