# Stack 'em high: rainbow stacks, red at the bottom, one stack per size; the n-th block scores 10 n.
# Dim warm light, where orange looks red and blue looks violet.
name: stack_em_high
event: stack_em_high
level: 1
seed: 1
T_world_camera: {translation: [8.8 mm, 150.4 mm, 1001 mm], rpy: [180 deg, 5.5 deg, 0]}
lighting:
  lights: [{direction: [-0.3, 0.1, -1], intensity: 0.35, colour_temperature_k: 2700}]
  ambient_intensity: 0.1
  ambient_colour_temperature_k: 2700
# The depth camera's error plane, drawn from the seed (docs/sim/camera.md).
camera:
  depth_offset: {random: [-15 mm, 15 mm]}
  depth_tilt: {random: [-1.2 deg, 1.2 deg]}
regions:
  - {name: tag_box, min: [-250 mm, -25 mm], max: [250 mm, 275 mm]}
keep_out:
  - {centre: [0, 0], radius: 110 mm}
random_blocks:
  - {region: tag_box, count: 6, sizes: [large]}
  - {region: tag_box, count: 6, sizes: [small]}
