# Three robots orbit the paper's target (seed 000 §IV: "two or three robots"): 3 m x 1 m
# rectangle at 0.06 m/s, once; each robot keeps 30° to its closest neighbour (chosen
# dynamically, seed 000 §III-B.3). Reference poses stand in for CoSLAM.
system: sim-three-robots
domain: 13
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
          robots: [r1, r2, r3]
          target_path: rectangle
          seed: 1
  base:
    components:
      - type: target_estimator
        name: target_estimator
        params:
          robots: [r1, r2, r3]            # camera positions for the visible-surface bias correction
          surface_offset_m: 0.13
      - type: metrics
        name: metrics
        params:
          robots: [r1, r2, r3]
  r1:
    components:
      - type: orbit_controller
        name: r1_controller
        params: {robot: r1, neighbours: [r2, r3]}
  r2:
    components:
      - type: orbit_controller
        name: r2_controller
        params: {robot: r2, neighbours: [r1, r3]}
  r3:
    components:
      - type: orbit_controller
        name: r3_controller
        params: {robot: r3, neighbours: [r1, r2]}
