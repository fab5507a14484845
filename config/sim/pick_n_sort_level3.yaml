# Pick 'n sort, level 3: mixed sizes in front of the arm with distractors (a cylinder and an arch in
# block colours) that must not be picked as blocks.
name: pick_n_sort_level3
event: pick_n_sort
level: 3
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
  - {name: front, min: [-350 mm, 100 mm], max: [350 mm, 375 mm]}
distractors:
  - {shape: cylinder, colour: orange, position: [-120 mm, 300 mm]}
  - {shape: arch, colour: blue, position: [150 mm, 180 mm], yaw: 20 deg}
random_blocks:
  - {region: front, count: [6, 8], sizes: [large, small]}
