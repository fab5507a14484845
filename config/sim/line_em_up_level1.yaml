# Line 'em up, level 1: 3 to 6 large blocks apart; one line in rainbow order. Level 2
# (line_em_up.yaml) mixes the sizes and pre-stacks some.
name: line_em_up_level1
event: line_em_up
level: 1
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
regions:
  - {name: tag_box, min: [-250 mm, -25 mm], max: [250 mm, 275 mm]}
keep_out:
  - {centre: [0, 0], radius: 110 mm}
random_blocks:
  - {region: tag_box, count: [3, 6], sizes: [large]}
