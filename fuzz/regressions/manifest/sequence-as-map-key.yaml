# The paper's run (seed 000 §IV): two robots orbit a target driving a 3 m x 1 m rectangle at
# 0.06 m/s, once; target 0.86 m, desired image ratio 0.6 (d̂_T ≈ 1.92 m), neighbours 30° apart.
# Until CoSLAM runs, world_sim's reference source publishes what CoSLAM would (noisy poses and
# dynamic points). One host per robot plus the base station, as on the real system; the
# simulator drives a deterministic lockstep clock (as fast as the CPU allows).
system: sim-two-robots
domain: 11
clock:
  mode: lockstep
  step: 10ms
  rate: 0          # 0: as fast as possible; 1: real time
  master: sim
hosts:
  sim:
    components:
      - type: world_sim
        nms:
          robots: [r1, r2]
          target_path: rectangle
          seed: 1
  base:
    components:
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
        params: {robot: r1,  [r2], neighbour: r2}
  r2:
    components:
      - type: orbit_controller
        name: r2_controller
        params: {robot: r2, neighbours: [r1], neighbour: r1}
