# A box plugs a 1 m doorway in a fixed wall across the room; pushed straight through (+x) it opens
# the doorway after about 1.3 m: a long straight push for the tuning tests (`pichs tune`).
name: doorway_box
workspace: {size: [8.0, 5.0]}
vehicle: {width: 0.8, start: [1.0, 2.5], goal: [7.0, 2.5]}
robots:
  - {name: r0, radius: 0.18, pose: [2.0, 1.2, 0.0]}
  - {name: r1, radius: 0.18, pose: [2.0, 3.8, 0.0]}
obstacles:
  - {name: wall_lo, shape: box, size: [0.2, 2.0], pose: [4.0, 1.0, 0.0], movable: false}
  - {name: wall_hi, shape: box, size: [0.2, 2.0], pose: [4.0, 4.0, 0.0], movable: false}
  - {name: box, shape: box, size: [0.6, 0.6], pose: [4.0, 2.5, 0.0], mass: 12.0}
