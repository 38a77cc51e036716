# Seed 000's real system (§IV): two iRobot Creates, each with one side-looking USB camera, an
# onboard computer running the camera driver, the Create adapter and the orbit controller; a base
# station running CoSLAM on the synchronised streams, the target estimator, and the Redis bridge
# that posts the robots' poses and the target to a Redis server (as the SFU base station did).
# No simulation anywhere. Site specifics (device paths, calibration files, the Redis host) go in
# an overlay or --set at launch (docs/hardware.md), e.g.
#   encircle launch deployment/robots-create.yaml --host r1 --overlay site.yaml
#   encircle launch deployment/robots-create.yaml --host r1 --set r1.r1_base.device=/dev/ttyUSB0
system: robots-create
domain: 20
hosts:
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
          scale_signal: camera_height
      - type: target_estimator
        name: target_estimator
        params:
          robots: [r1, r2]
          surface_offset_m: 0.13
          acquire_window_s: 1.5       # the robots start on a separated, consistently moving target only
      - type: redis_bridge
        name: redis
        params:
          host: 127.0.0.1             # the base station's redis-server; set per site
          to_redis:
            - {topic: rt/r1/pose, type: geometry_msgs/msg/PoseWithCovarianceStamped}
            - {topic: rt/r2/pose, type: geometry_msgs/msg/PoseWithCovarianceStamped}
            - {topic: rt/target/estimate, type: encircle/msg/TargetEstimate}
  r1:
    components:
      - type: camera
        name: r1_camera
        params:
          robot: r1
          source: device
          device: /dev/encircle-camera-r1   # udev name (docs/hardware.md)
          fps: 30
          width_px: 640
          height_px: 480
      - type: create_base
        name: r1_base
        params:
          robot: r1
          model: create1                    # the SFU robots: Create 1, 57600 baud
          device: /dev/encircle-create-r1
      - type: orbit_controller
        name: r1_controller
        params: {robot: r1, neighbours: [r2], neighbour: r2}
  r2:
    components:
      - type: camera
        name: r2_camera
        params:
          robot: r2
          source: device
          device: /dev/encircle-camera-r2
          fps: 30
          width_px: 640
          height_px: 480
      - type: create_base
        name: r2_base
        params:
          robot: r2
          model: create1
          device: /dev/encircle-create-r2
      - type: orbit_controller
        name: r2_controller
        params: {robot: r2, neighbours: [r1], neighbour: r1}
