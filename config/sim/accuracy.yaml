# The evaluation scene with the hidden arm differences on: a few mm of link length, a fraction of
# a degree of joint zero offset and some backlash, as a real RX200 has. Blocks at known places.
name: accuracy
seed: 1
T_world_camera: {translation: [8.8 mm, 150.4 mm, 1001 mm], rpy: [180 deg, 5.5 deg, 0]}
# The lab's lamp and the depth camera's error plane, drawn from the seed (docs/sim/camera.md):
# dim to bright (x4), warm to cool, the lamp anywhere around and 50-85 deg up, and the depth
# reading off by a plane of up to about 35 mm across the board.
lighting:
  brightness: {random: [0.35, 1.4]}
  colour_temperature: {random: [2700, 6500]}
  light_azimuth: {random: [0 deg, 360 deg]}
  light_elevation: {random: [50 deg, 85 deg]}
  ambient_intensity: 0.25
camera:
  depth_offset: {random: [-15 mm, 15 mm]}
  depth_tilt: {random: [-1.2 deg, 1.2 deg]}
arm_differences:
  link_length_offsets: [1 mm, 2 mm, -1.5 mm, 0.5 mm, 1 mm]
  joint_zero_offsets: [0.3 deg, -0.4 deg, 0.25 deg, 0.3 deg, -0.2 deg]
  backlash: [0.2 deg, 0.3 deg, 0.3 deg, 0.4 deg, 0.4 deg]
blocks:
  - {colour: red, size: large, position: [-150 mm, 200 mm]}
  - {colour: green, size: large, position: [0 mm, 250 mm]}
  - {colour: blue, size: large, position: [150 mm, 200 mm]}
  - {colour: yellow, size: small, position: [-100 mm, 125 mm], yaw: 30 deg}
  - {colour: violet, size: small, position: [100 mm, 125 mm], yaw: -20 deg}
