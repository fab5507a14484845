# armlabd.yaml: what `armlabd run` drives, and how. Every key is optional except where a comment
# says otherwise; without this file the daemon runs the simulated cell with the values below.
# Check your edits with `armlabd check-config` (it names the file, line and column of each mistake).
# Relative paths are taken from this file's folder. Numbers are SI; a unit is allowed ("30 Hz",
# "2 deg", "150 ms"). docs/config.md describes every key.

cell: sim                  # sim: the simulated cell; hardware: the real arm (needs hardware: below)

sim:
  scene: pick_n_stack      # a name from sim/ next to this file, or a file path (with a '/')
  # seed: 7                # overrides the scene's seed (its random blocks)

# Checked even with cell: sim, so it is right on the day you switch.
hardware:
  port: /dev/ttyDXL        # required: the U2D2's serial port (see `armlabd servo scan --port`)
  camera:
    source: replay         # required: realsense (a build with librealsense2) | replay
    # serial: "123456789012"  # realsense: which camera (default: the first found)
    # width: 640           # realsense: colour and depth resolution (an L515: 1280 x 720)
    # height: 480
    dir: /var/lib/armlabd/replay  # replay: a snapshot folder, or a folder of them (in order)
    frame_rate: 30 Hz      # replay: frames per second
    loop: true             # replay: start over after the last frame

control:
  rate: 200 Hz             # the control loop, 10 to 1000 Hz
  realtime: true           # SCHED_FIFO and mlockall for the control thread, when allowed

# The safety supervisor (docs/safety.md). The values here are the defaults.
safety:
  limit_margin: 0.035 rad      # 2 deg past a joint's position limit is tolerated (0 to 20 deg)
  velocity_margin: 0.25        # tolerated fraction above a joint's velocity limit (0 to 1)
  following_error: 0.15 rad    # how far a joint may trail its goal at rest, 8.6 deg (0.5 to 60 deg)
  following_lag: 100 ms        # ... plus this much of its recent peak speed (0 to 1 s)
  following_error_time: 150 ms # ... for this long before it faults (0 to 2 s)
  max_consecutive_bus_failures: 5  # failed reads of one servo in a row before a fault (1 to 1000)
  command_stale: 250 ms        # a move older than this when it arrives is refused (10 ms to 10 s)
  command_mismatch: 0.02 rad   # a move must start within 1.1 deg of the goal (0.1 to 30 deg)
  estop_deceleration: 8 rad/s^2  # braking of an e-stop or fault; a stop brakes at half (0.1 to 100)
  fault_policy: hold           # after a fault has braked to rest: hold | torque_off
  estop_policy: hold           # after an e-stop has braked to rest: hold | torque_off
  reboot_wait: 1.5 s           # after rebooting a servo with a hardware error, before torque

socket: ""                 # empty: $ARMLABD_SOCKET, $RUNTIME_DIRECTORY, /run/armlabd, or /tmp
state_dir: ""              # snapshots, telemetry, results; empty: $STATE_DIRECTORY, else ./runs

# The web endpoint (docs/web.md): /metrics for Prometheus, the state as JSON, moves and the e-stop
# as POSTs. `web: false` turns it off. Off loopback every move needs the token.
web:
  address: 127.0.0.1       # 0.0.0.0 (every interface) needs token:
  port: 8080               # 0: any free port (the log says which)
  # token: ""              # 16 characters or more; sent as "Authorization: Bearer <token>"
  # token_file: /var/lib/armlabd/web-token   # or the token kept in a file (chmod 600)
  # root: /usr/local/share/armlabd/web   # the page's files; default: found beside armlabd
