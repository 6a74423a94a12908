# A fixed wall across the room with one doorway, plugged by a light box: one push opens it.
name: one_box
workspace: {size: [8.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [7.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [2.2, 1.2, 0.0]}
  - {name: r1, radius: 0.18, pose: [2.2, 2.8, 0.0]}
obstacles:
  - {name: wall_lo, shape: box, size: [0.2, 2.4], pose: [4.0, 1.2, 0.0], movable: false}
  - {name: door, shape: box, size: [0.6, 0.6], pose: [4.0, 3.3, 0.0], mass: 6.0}
