# ReactorX-200 (RX200): the whole arm in one file. SI numbers, or strings with a unit.
# Sources: the manufacturer's motor config, URDF and spec sheet (see docs/ and facts).
name: rx200

bus:
  baud: 1000000            # servos are set to 1 Mbps at the factory of the arm kit
  return_delay: 0 s        # Return Delay Time register 0 (the default 500 us costs 3 ms a cycle)

# The five arm joints, base to tip. Angles: count 2048 is 0 rad, 4096 counts a turn.
# direction multiplies the servo's angle (after its Drive Mode) to give the joint angle;
# zero_offset is the joint angle where the servo reads 2048.
joints:
  - name: waist
    servo: {id: 1, model: XL430-W250, reverse: false}
    direction: 1
    zero_offset: 0 rad
    limits: {min: -180 deg, max: 180 deg, velocity: 3.14 rad/s, acceleration: 5 rad/s^2, jerk: 50 rad/s^3}
  - name: shoulder
    servo: {id: 2, model: XM430-W350, reverse: false, shadow: {id: 3, reverse: true}}
    direction: 1
    zero_offset: 0 rad
    limits: {min: -1.8850, max: 1.9722, velocity: 1.0 rad/s, acceleration: 5 rad/s^2, jerk: 50 rad/s^3}
  - name: elbow
    servo: {id: 4, model: XM430-W350, reverse: true}
    direction: 1
    zero_offset: 0 rad
    limits: {min: -1.8850, max: 1.6232, velocity: 3.14 rad/s, acceleration: 5 rad/s^2, jerk: 50 rad/s^3}
  - name: wrist_angle
    servo: {id: 5, model: XL430-W250, reverse: true}
    direction: 1
    zero_offset: 0 rad
    limits: {min: -1.7453, max: 2.1468, velocity: 3.14 rad/s, acceleration: 5 rad/s^2, jerk: 50 rad/s^3}
  - name: wrist_rotate
    servo: {id: 6, model: XL430-W250, reverse: false}
    direction: 1
    zero_offset: 0 rad
    limits: {min: -180 deg, max: 180 deg, velocity: 3.14 rad/s, acceleration: 5 rad/s^2, jerk: 50 rad/s^3}

gripper:
  servo: {id: 7, model: XL430-W250, reverse: false}
  # finger = horn_radius sin(t) + sqrt(link^2 - (horn_radius cos t)^2), t the servo angle
  horn_radius: 14 mm
  link_length: 24 mm
  finger_min: 15 mm        # each finger from the centre: opening 30 mm
  finger_max: 37 mm        # opening 74 mm
  # The lab's pads on the fingers' inner faces, each this thick (optional, default 0): bare
  # fingers close to 30 mm and cannot hold the 25 mm blocks. With 5 mm pads the grip opens 20 to
  # 64 mm. Measure yours.
  finger_pad: 5 mm
  grasp_pwm: 250           # of 885: the vendor's closing effort; full PWM on a rigid block overloads
  stall_velocity: 0.05 rad/s

# Wrist-angle axis to the tool point (between the finger tips). Stock gripper 158.575 mm; many lab
# grippers are longer (174 mm is common): measure yours.
tool_length: 158.575 mm

kinematics:
  # Product of exponentials in the base frame (x forward, z up, origin at the base plate).
  # M is the wrist frame (on the wrist-angle axis, where the tool axis starts) at all-zero joints;
  # the tool frame is M translated by tool_length along its x axis.
  pox:
    M: {translation: [0.25, 0, 0.30457]}
    # [wx, wy, wz, vx, vy, vz] with v = -w x q, q a point on the axis.
    screws:
      - [0, 0, 1, 0, 0, 0]
      - [0, 1, 0, -0.10457, 0, 0]
      - [0, 1, 0, -0.30457, 0, 0.05]
      - [0, 1, 0, -0.30457, 0, 0.25]
      - [1, 0, 0, 0, 0.30457, 0]
  # Standard DH: theta_i = q_i + theta_offset. The last DH frame sits on the wrist point;
  # T_dh_wrist turns it into the wrist frame (base axes at zero), and the tool is tool_length
  # further along the wrist x axis, as for PoX. check-config verifies the two forms agree.
  dh:
    - {a: 0,       alpha: -90 deg, d: 0.10457, theta_offset: 0}
    - {a: 0.20615528128088303, alpha: 0, d: 0, theta_offset: -1.3258176636680326}
    - {a: 0.2, alpha: 0, d: 0, theta_offset: 1.3258176636680326}
    - {a: 0,       alpha: 90 deg,  d: 0,       theta_offset: 90 deg}
    - {a: 0,       alpha: 0,       d: 0,       theta_offset: 0}
  T_dh_wrist: {rpy: [0, -90 deg, 0]}

# Arm base in the board's world frame: on the lab board the arm points along world +y.
T_world_base: {translation: [0, 0, 0], rpy: [0, 0, 90 deg]}

poses:
  home: [0, 0, 0, 0, 0]
  sleep: [0, -1.80, 1.55, 0.8, 0]
  # Folded as for sleep, turned a quarter: the camera looks at the board from here as well as from
  # sleep, since each pose hides what the other shows (at sleep the gripper hides blocks in front
  # of the arm; here the upper arm and the gripper lie across the board's x axis). The tool stays
  # in the tag box and low, as the lab's events ask.
  look: [1.5708, -1.80, 1.55, 0.8, 0]

# For the simulator: link masses (kg) from the manufacturer's URDF.
masses:
  base: 0.766
  shoulder: 0.258
  upper_arm: 0.298
  forearm: 0.259
  wrist: 0.085
  gripper: 0.073
  gripper_bar: 0.034
  finger: 0.016
