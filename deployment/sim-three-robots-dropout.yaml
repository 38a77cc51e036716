# Dropout (issue 13): the three-robot orbit of sim-three-robots.yaml, and r3's host leaves at
# 40 s (its controller stops; its base stops where it is, 0.5 s after the last command). The
# clock master drops the host and the run goes on, deterministically (lockstep). r1 and r2 drop r3
# from their team 0.85 s later (orbit_controller neighbour_timeout_s 0.8 s: r3's rt/r3/orbit/state
# went silent), re-pair by Table I's closest-neighbour rule (seed 000 §III-B.3), and keep off r3's
# parked base: r2, 0.9 m behind it, backs up (r1 with it) until it can pass it outside, then both
# pass at the pass speed (pass_speed_mps); the metrics mark the dropout and judge the criteria on
# r1 and r2 after it (docs/results.md "Dropout in lockstep", "Backing up", "Pace while passing").
# The paper's run is sim-three-robots.yaml.
system: sim-three-robots-dropout
domain: 24
clock:
  mode: lockstep
  step: 10ms
  rate: 0
  master: sim
  may_leave: [r3]
  leave_at: {r3: 40s}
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
