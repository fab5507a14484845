# Pick 'n stack, level 1, on an arm that is not the model: the accuracy scene's hidden differences
# (a few mm of link length, a fraction of a degree of joint zero offset, some backlash, as a real
# RX200 has) under pick 'n stack's seeded blocks, light and depth error. What the planner knows of
# the arm is config/rx200.yaml only; the camera and the place correction make up the rest.
name: pick_n_stack_accuracy
event: pick_n_stack
level: 1
seed: 1
T_world_camera: {translation: [8.8 mm, 150.4 mm, 1001 mm], rpy: [180 deg, 5.5 deg, 0]}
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
regions:
  - {name: tag_box, min: [-250 mm, -25 mm], max: [250 mm, 275 mm]}
keep_out:
  - {centre: [0, 0], radius: 110 mm}      # the arm's base and shoulder
random_blocks:
  - {region: tag_box, count: [3, 6], sizes: [large]}
