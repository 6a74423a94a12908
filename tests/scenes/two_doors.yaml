# Two fixed walls, each with a doorway plugged by a box: the corridor needs two pushes, in order.
name: two_doors
workspace: {size: [9.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [8.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.8, 1.2, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.8, 2.8, 0.0]}
obstacles:
  - {name: wall_a, shape: box, size: [0.2, 2.4], pose: [3.0, 1.2, 0.0], movable: false}
  - {name: door_a, shape: box, size: [0.6, 0.6], pose: [3.0, 3.3, 0.0], mass: 6.0}
  - {name: wall_b, shape: box, size: [0.2, 2.4], pose: [6.0, 2.8, 0.0], movable: false}
  - {name: door_b, shape: box, size: [0.6, 0.6], pose: [6.0, 0.7, 0.0], mass: 6.0}
