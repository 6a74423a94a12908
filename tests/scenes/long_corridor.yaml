# Two rooms joined by a corridor 1 m wide and 4 m long with a box inside (5 cm to spare on each side):
# the box goes down the corridor into the next room in two pushes (each at most 2 m), then aside.
name: long_corridor
workspace: {size: [10.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [9.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.0, 0.6, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.0, 3.4, 0.0]}
obstacles:
  - {name: lo, shape: box, size: [4.0, 1.5], pose: [5.0, 0.75, 0.0], movable: false}
  - {name: hi, shape: box, size: [4.0, 1.5], pose: [5.0, 3.25, 0.0], movable: false}
  - {name: box, shape: box, size: [0.6, 0.9], pose: [3.8, 2.0, 0.0], mass: 6.0}
