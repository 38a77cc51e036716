# encircle QoS profiles. Every component port names one of these; a manifest may override a
# port's profile. Values are documented with why. Durations take a unit (ns, us, ms, s, min) or
# 'infinite'. Loaded by encircle::dds::QosProfileSet (unknown keys and bad values are errors).
#
# Compatibility (DDS request-vs-offered): a writer must offer at least what a reader requests —
# reliability (reliable >= best_effort), durability (transient_local >= volatile), a deadline
# period no longer than the reader's, liveliness kind/lease at least as strict, the same ownership.
# `encircle validate` checks every writer/reader pair of a deployment against these rules.
#
# Lockstep simulation runs (clock.mode: lockstep) turn every endpoint RELIABLE/KEEP_ALL and drop
# deadline/lifespan on the wire (Cyclone evaluates those on the wall clock); the executor then
# applies the profile's depth and visibility in simulation time. Real deployments use these
# values as written.
version: 1
profiles:
  sensor_stream:
    doc: camera images, frame sets and feature tracks — the newest frames matter, a late frame is worthless
    # Feature tracks (24 KB per 1000-feature set) measured the same way: best effort delivered
    # 36.7 / 14.2 / 0.4 % at 5 / 10 / 20 % loss, this profile 98.3 / 92.5 / 70.8 % (docs/qos.md).
    # Reliable keep_last 2, measured (docs/qos.md, benchmarks/dds/bench_dds_loss): a 40 KB JPEG is
    # ~32 WiFi-sized datagrams and best effort loses the whole image if any one is lost —
    # (1 − p)^32: 20 % of images delivered at 5 % packet loss, 0 % at 20 %. Reliable keep_last 2
    # repairs the lost fragments of the newest two frames only (the writer history never grows,
    # so a slow or lossy reader cannot throttle the camera): 98 % / 88 % / 65 % delivered at
    # 5 / 10 / 20 % loss, newest image ≤ 205 ms old (p99), and no cost on a clean link.
    # Keep-all reliable is the collapse case (camera throttled, 430 ms old at 20 %).
    # Best-effort readers (e.g. ROS 2 viewers with sensor_data QoS) still match.
    reliability: reliable
    # A keep_last writer never blocks on its history; the bound only guards the unexpected.
    max_blocking_time: 30ms
    # Volatile: a late-joining SLAM must not receive old frames.
    durability: volatile
    # Two samples: the sync component can pair a frame that arrives just after its neighbour's
    # without the newest overwriting it, and depth 2 delivered more than depth 1 under loss
    # (93 / 74 / 56 % with depth 1); more would only add latency (rtabmap_ros#1054).
    history: keep_last
    depth: 2
    deadline: infinite

  state:
    doc: poses, estimates, small samples — the newest value supersedes the previous one
    # Best effort: a lost pose is superseded 33 ms later by the next; retransmits would arrive stale.
    reliability: best_effort
    durability: volatile
    history: keep_last
    depth: 1
    # 500 ms: at 30 Hz that is 15 missed samples, at 10 Hz five. Readers (controllers) treat a
    # longer silence as stale and stop; Cyclone reports it as requested-deadline-missed.
    deadline: 500ms

  command:
    doc: velocity and servo commands — never execute a stale command
    # Best effort + keep_last 1: the newest command is the only one worth executing.
    reliability: best_effort
    durability: volatile
    history: keep_last
    depth: 1
    # A command older than 300 ms is dropped, never executed (Create at 0.5 m/s moves 15 cm).
    lifespan: 300ms
    # Controllers publish at >= 10 Hz; a base adapter stops the robot when nothing arrives for
    # 500 ms (its own timeout uses the same value).
    deadline: 500ms

  latched:
    doc: calibration, camera info, map frame — late joiners get the last value
    reliability: reliable
    # Transient local keep_last 1: like a ROS latched topic.
    durability: transient_local
    history: keep_last
    depth: 1

  event:
    doc: component status, warnings — every change counts
    reliability: reliable
    # Writers block at most 50 ms if a monitor is slow, then the write fails and is logged:
    # a status publisher must never stall a component.
    max_blocking_time: 50ms
    durability: volatile
    # Bounded keep-all: no event is overwritten, memory stays bounded.
    history: keep_all
    max_samples: 1000

  truth:
    doc: simulation ground truth for metrics — evaluation must see every sample
    reliability: reliable
    max_blocking_time: 100ms
    durability: volatile
    history: keep_last
    depth: 50
