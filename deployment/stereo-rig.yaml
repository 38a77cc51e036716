# Seed 001's real system (§3-4, §7-12): a stereo rig of two USB cameras on a pan gearbox
# (Pololu Micro Maestro) on an iRobot Create, tracked by OptiTrack (NatNet): stereo_camera pairs
# and rectifies the two cameras with the stereo calibration (encircle calibrate stereo),
# stereo_target detects the balls and markers and triangulates them in world with the rig's
# motion-capture pose, nbv_planner fuses them and picks the next best view, goto_controller drives
# the Create there (create_base) while the pan servo points the rig (pan_servo). No simulation.
# Everything runs on the robot's computer (the seed received the motion capture on the robot);
# mocap can as well run on a base station on the same DDS domain.
#
# Motion-capture bodies: `r1` on the Create (the base pose for goto_controller and the pan), `rig1`
# on the rig itself (its pose for the triangulation; stereo_target's pose_offset is the rig frame
# in that body, `rig_offset` of encircle calibrate hand-eye). Without poses nothing moves.
#
# Site specifics go in an overlay or --set at launch (docs/hardware.md "stereo_camera"): camera
# and serial device names, the calibration folder, the Motive host and the hand-eye offset (the
# planner takes the rectified intrinsics from the rig's camera_info, which stereo_camera
# publishes from the calibration), e.g.
#   encircle launch deployment/stereo-rig.yaml --host r1 --overlay site.yaml
#   encircle launch deployment/stereo-rig.yaml --host r1 --set r1.rig.calibration_dir=/etc/encircle/rig1
system: stereo-rig
domain: 22
hosts:
  r1:
    components:
      - type: mocap
        name: mocap
        params:
          server_address: 127.0.0.1         # the Motive PC; set per site
          bodies: [r1, rig1]
          topics: [rt/r1/pose, rt/rig1/camera/pose]
          message: pose_with_covariance
          up_axis: y                        # Motive's default streaming up axis
      - type: stereo_camera
        name: rig
        params:
          rig: rig1
          left_source: device
          right_source: device
          left_device: /dev/encircle-rig-left    # udev names (docs/hardware.md)
          right_device: /dev/encircle-rig-right
          fps: 30
          width_px: 640
          height_px: 480
          fourcc: MJPG
          calibration_dir: /etc/encircle/rig1    # left.yaml, right.yaml, stereo.yaml
          stamp_tolerance_s: 0.017               # free-running cameras at 30 Hz: half a period
      - type: stereo_target
        name: targets
        params:
          rig: rig1
          source: images
          marker_ids: [0, 1]
          pose: rt/rig1/camera/pose
          pose_offset: []                        # rig_offset of encircle calibrate hand-eye
      - type: nbv_planner
        name: nbv
        params:
          rig: rig1
          robot: r1
          base: create_pan
          f_px: 700                              # until the rig's camera_info arrives
          cx_px: 319.5
          cy_px: 239.5
          baseline_m: 0.2
          mount_yaw_deg: 0
          mount_height_m: 0.45
          step_m: 0.3
          min_range_m: 0.6
          max_iterations: 30
          room: [-3.5, 6.5, -3.5, 4.5]           # the lab's walls, world frame
      - type: goto_controller
        name: drive
        params: {robot: r1, align_yaw: false, speed_mps: 0.2, stop_radius_m: 0.02}
      - type: create_base
        name: base
        params:
          robot: r1
          model: create1                         # seed 001's Create; create2 for a Create 2
          device: /dev/encircle-create-r1
      - type: pan_servo
        name: pan
        params:
          robot: r1
          device: /dev/encircle-maestro
          channel: 0                             # and home_mode/home_deg as set in the Maestro (docs/hardware.md)
