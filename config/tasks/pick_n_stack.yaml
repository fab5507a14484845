# Pick 'n stack (facts/armlab.md): the blocks start inside the tag 1-4 rectangle; stack them 3 high
# on top of the tags. Two stacks of three use up to six blocks (level 1 has 3 to 6 large ones;
# level 2 mixes sizes and may pre-stack). The lab's limit is 120 s; the tool stays inside the tag
# box and below 300 mm, which these targets do.
name: pick_n_stack
event: pick_n_stack
levels: [1, 2]
description: stack the blocks three high on the tags, large ones first
steps:
  - move: home
  # Level 2 may pre-stack: those come apart first, their blocks set down in the box.
  - unstack: {region: tag_box, to: tag_box}
  - repeat:
      times: 2
      steps:
        - stack: {height: 3, from: tag_box, tag: [1, 2, 3, 4]}
  - move: sleep
