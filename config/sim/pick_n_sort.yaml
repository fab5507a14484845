# Pick 'n sort, level 2: large and small blocks in front of the arm (y > 0); small ones go to the
# left zone, large ones to the right, both in the half-plane behind the arm (y < 0).
name: pick_n_sort
event: pick_n_sort
level: 2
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
random_blocks:
  - {region: front, count: [6, 9], sizes: [large, small]}
