# The QoS sweep with CoSLAM in the loop (issue 13; docs/network.md, "QoS experiments"): the
# real-time closed loop on SLAM alone (rendered cameras -> sync -> coslam -> target_estimator ->
# orbit controllers), each host in a network namespace, random loss by nftables on the links of
# the hosts that stand for the robots: sim (whose cameras' images cross it, as a robot's camera
# stream crosses its WiFi) and r1, r2 (their estimates and commands).
#   sudo encircle experiment deployment/experiments/coslam-loss-sweep.yaml --out runs/coslam-sweep
# 3 runs of 60 s (about 4 min). Figures: docs/results.md.
experiment: coslam-loss-sweep
manifest: ../sim-two-robots-coslam-realtime.yaml
network: netns
clock: wall
duration: 60s
loss_percent: [0, 5, 10]
links: [sim, r1, r2]
profiles:
  shipped: {}
require_path_completed: false
