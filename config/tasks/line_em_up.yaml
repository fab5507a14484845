# Line 'em up (facts/armlab.md): blocks, possibly pre-stacked up to 4 high, go into lines in rainbow
# order, one line per size: centres within 30 mm of a straight line, each line shorter than 300 mm.
# The lines run behind the arm, clear of the tag box the blocks start in. A colour with no block
# is skipped and the others keep their order. The lab's limit is 600 s.
name: line_em_up
event: line_em_up
levels: [1, 2]
description: one rainbow line per size, behind the arm
steps:
  - move: home
  - unstack: {region: tag_box, to: front}
  - line_up: {colours: rainbow, size: large, from: [60 mm, -120 mm], to: [310 mm, -120 mm], spacing: 48 mm}
  - line_up: {colours: rainbow, size: small, from: [-60 mm, -120 mm], to: [-260 mm, -120 mm], spacing: 40 mm}
  - move: sleep
