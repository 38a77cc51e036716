# The QoS sweep of the paper's orbit with the reference source (issue 13; docs/network.md, "QoS
# experiments"): seed 000's two-robot run on the wall clock (the declared QoS profiles on the
# wire), each host in a network namespace, random loss by nftables on both robots' links (what
# r1 and r2 send and are sent: the robots' WiFi), and a 2 Mbit/s cap per robot link.
#   sudo encircle experiment deployment/experiments/loss-sweep.yaml --out runs/loss-sweep
# 10 runs of 60 s (about 11 min). The target's path takes ~140 s: a 60 s run judges the first
# 40 % of it (settled from 10 s on) and does not require the path's end. Figures: docs/results.md.
experiment: loss-sweep
manifest: ../sim-two-robots.yaml
network: netns
clock: wall
duration: 60s
loss_percent: [0, 5, 10, 20, 30]
links: [r1, r2]
bandwidth_mbit: [0, 2]
profiles:
  shipped: {}
require_path_completed: false
