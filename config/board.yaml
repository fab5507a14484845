# The lab board and its AprilTags. World frame (facts/armlab.md): origin on the board surface
# directly under the waist axis, z up, +y where the arm points at waist = 0, +x to its right.
board:
  x: [-500 mm, 500 mm]
  y: [-175 mm, 475 mm]

tags:
  family: tagStandard41h12
  # The detector's tag size: the side of the 5-cell border square (cells of 5 mm; the tag is
  # printed 45 mm wide with its outer data ring).
  size: 25 mm
  list:
    # centre: [x, y, z] in the world; yaw (optional): rotation of the printed tag about z.
    - {id: 1, centre: [-250 mm, -25 mm, 0 mm]}
    - {id: 2, centre: [250 mm, -25 mm, 0 mm]}
    - {id: 3, centre: [250 mm, 275 mm, 0 mm]}
    - {id: 4, centre: [-250 mm, 275 mm, 0 mm]}

# Named regions tasks refer to (docs/tasks.md): box (x and y ranges), half_plane (a point on its
# edge and a normal pointing in) or tag (a disc of radius around a tag). A task may add its own.
regions:
  - {name: board, box: {x: [-500 mm, 500 mm], y: [-175 mm, 475 mm]}}
  - {name: tag_box, box: {x: [-250 mm, 250 mm], y: [-25 mm, 275 mm]}}
  # In front of the arm (where pick 'n sort's blocks start) and behind it.
  - {name: front, half_plane: {point: [0, 0], normal: [0, 1]}}
  - {name: back, half_plane: {point: [0, 0], normal: [0, -1]}}
  # The sort zones as the lab scores them: the negative half-plane, small blocks to the arm's left
  # (-x), large to its right (+x).
  - {name: sort_small, box: {x: [-500 mm, 0 mm], y: [-175 mm, 0 mm]}}
  - {name: sort_large, box: {x: [0 mm, 500 mm], y: [-175 mm, 0 mm]}}
  - {name: around_tag_1, tag: 1, radius: 60 mm}
  - {name: around_tag_2, tag: 2, radius: 60 mm}
  - {name: around_tag_3, tag: 3, radius: 60 mm}
  - {name: around_tag_4, tag: 4, radius: 60 mm}
