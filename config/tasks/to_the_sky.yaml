# To the sky (facts/armlab.md): as many large blocks as possible in one stack (the class record is
# 20, about 750 mm). The stack stands behind the arm, clear of the region the blocks start in; it
# grows until the arm cannot place one more block on it. The lab's limit is 600 s.
name: to_the_sky
event: to_the_sky
levels: [1]
description: one stack of large blocks, as high as the arm reaches
steps:
  - move: home
  - stack: {size: large, height: max, at: [0 mm, -150 mm]}
  # Home, not sleep: folding to sleep swings the elbow back through the stacks behind the arm.
  - move: home
