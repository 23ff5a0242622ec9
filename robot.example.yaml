# The thesis robot (§5.2, fig. 5.2): an iRobot Create 1, an ITG-3200 gyro on an Arduino Nano,
# and five webcams at equal 72° intervals (three Microsoft LifeCam HD-3000, two Logitech C310).
#
#   robot-run --placement cd.yaml --robot robot.example.yaml --measure
#
# Validated by runtime/robot_config.py; a wrong field gets one line naming it, exit 2.
name: thesis-create

create:
  port: /dev/serial/by-id/usb-FTDI_FT232R_USB_UART_A600CREATE-if00-port0   # the Create's cable
  baud: 57600
  mode: safe          # safe | full  (safe: the Create stops itself on a wheel drop)
  sensors: stream     # stream (148, every 15 ms) | query (149 polling)
  reconnect_attempts: 20  # reopens of a lost serial link, 0.5 s apart, then the run ends (exit 1)
  restart_attempts: 5     # Start + Stream again after each 1 s without a valid sensor frame

gyro:
  enabled: true
  port: /dev/serial/by-id/usb-1a86_USB2.0-Serial-if00-port0   # the Nano (runtime/firmware/)
  baud: 115200
  calibration_s: 2.0  # bias estimated while the robot stands still at start

# mount_yaw_deg: counter-clockwise from the robot's heading.  Without a calibration a camera uses
# its model's nominal pinhole (fx from the model's hfov_deg, principal point at the centre, no
# distortion).  With `calibration: FILE` (from `rctag calibrate-camera`, relative to this file's
# folder, made at the camera's width x height) the rig uses the measured fx, fy, cx, cy and
# distortion, and the field of view follows from fx.  For example:
#   - {device: 0, model: MLC3000, mount_yaw_deg: 0, calibration: cam0.yaml}
# `driver:` names the camera driver that opens `device` (default v4l2: OpenCV's V4L2 capture in
# MJPG; others plug in through the entry-point group rctag_robot.camera_drivers).
cameras:
  - {device: /dev/v4l/by-path/pci-0000:00:14.0-usb-0:1.1:1.0-video-index0, model: MLC3000, mount_yaw_deg: 0}
  - {device: /dev/v4l/by-path/pci-0000:00:14.0-usb-0:1.2:1.0-video-index0, model: LC310, mount_yaw_deg: 72}
  - {device: /dev/v4l/by-path/pci-0000:00:14.0-usb-0:1.3:1.0-video-index0, model: MLC3000, mount_yaw_deg: 144}
  - {device: /dev/v4l/by-path/pci-0000:00:14.0-usb-0:1.4:1.0-video-index0, model: LC310, mount_yaw_deg: 216}
  - {device: 4, model: MLC3000, mount_yaw_deg: 288, width: 640, height: 480, fps: 30}

detector:
  family: rctag
  profile: camera     # each camera's model profile (MLC3000 / LC310); or one profile name
  params: {}          # codec.profiles.RCTagParams overrides, e.g. {t_c: 9}
  workers: 2          # detection threads
  jpeg_quality: 80    # of the recorded frames (the simulator's webcams are recorded as they sent them)

motion:
  drive_mm_s: 300
  turn_wheel_mm_s: 120

navigation:           # thesis §5.4
  observe_every_m: 1.0
  observe_turn_deg: 36
  max_bumps: 10
  max_distance_m: 4.0
  backoff_m: 0.10
  reach_tolerance_m: 0.20   # within this, at most max_corrections more legs ...
  fine_tolerance_m: 0.02    # ... toward the waypoint, unless the estimate is within this
  max_corrections: 2        # 0: accept at reach_tolerance_m (the procedure before 2026-12-24)
  reverse_within_m: 0.10    # a shorter leg to a point behind is driven backwards

watchdog_s: 0.5       # no sensor data for this long: Drive 0
