# A wall of three fixed pieces with one doorway (y 1.5-2.5, W + 0.2 m), a box in it with 5 cm to
# spare on each side: it cannot go sideways; pushed through the door into the next room, the
# corridor opens.
name: doorway_through
workspace: {size: [7.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [6.0, 1.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.5, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.5, 3.5, 0.0]}
obstacles:
  - {name: wall_a, shape: box, size: [0.2, 0.8], pose: [3.0, 0.4, 0.0], movable: false}
  - {name: wall_b, shape: box, size: [0.2, 0.7], pose: [3.0, 1.15, 0.0], movable: false}
  - {name: wall_c, shape: box, size: [0.2, 1.5], pose: [3.0, 3.25, 0.0], movable: false}
  - {name: door, shape: box, size: [0.6, 0.9], pose: [3.0, 2.0, 0.0], mass: 6.0}
