# Pick 'n sort (facts/armlab.md): blocks start in front of the arm (the positive half-plane); small
# ones go to the left, large ones to the right, in the negative half-plane. A block scores when it
# is fully inside its zone. Level 2 may pre-stack (unstacked first); level 3 adds distractors, which
# are not blocks and stay where they are. The lab's limit is 180 s.
name: pick_n_sort
event: pick_n_sort
levels: [1, 2, 3]
description: small blocks to the left zone, large to the right
steps:
  - move: home
  - unstack: {region: front}
  - sort: {by: size, from: front, small: sort_small, large: sort_large}
  - move: sleep
