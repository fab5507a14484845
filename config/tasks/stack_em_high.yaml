# Stack 'em high (facts/armlab.md): rainbow stacks, red at the bottom, one stack per size; the n-th
# block of a stack scores 10 n. The stacks stand behind the arm, clear of the tag box the blocks
# start in. The lab's limit is 600 s.
name: stack_em_high
event: stack_em_high
levels: [1]
description: a rainbow stack of the large blocks and one of the small ones
steps:
  - move: home
  - unstack: {region: tag_box, to: front}
  - stack: {colours: rainbow, size: large, at: [150 mm, -100 mm]}
  - stack: {colours: rainbow, size: small, at: [-150 mm, -100 mm]}
  # Home, not sleep: folding to sleep swings the elbow back through the stacks behind the arm.
  - move: home
