# Two gates across the room (fixed pillars at x = 3 and x = 7 leaving a 1.6 m opening), each
# plugged by a light box (8 kg: one robot pushes it) in its middle, 0.5 m each side of it: less
# than the vehicle's 0.8 m. Two robots wait on the start side of the first gate, two between the
# gates: the two pushes that open the gates need disjoint robots and obstacles 4 m apart.
name: two_gates_four_robots
workspace: {size: [10.0, 4.0]}
vehicle: {width: 0.8, start: [0.6, 2.0], goal: [9.4, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.5, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.5, 3.5, 0.0]}
  - {name: r2, radius: 0.18, pose: [4.5, 0.5, 0.0]}
  - {name: r3, radius: 0.18, pose: [5.5, 3.5, 0.0]}
obstacles:
  - {name: lo1, shape: box, size: [0.4, 1.2], pose: [3.0, 0.6, 0.0], movable: false}
  - {name: hi1, shape: box, size: [0.4, 1.2], pose: [3.0, 3.4, 0.0], movable: false}
  - {name: b1, shape: box, size: [0.4, 0.6], pose: [3.0, 2.0, 0.0], mass: 8.0}
  - {name: lo2, shape: box, size: [0.4, 1.2], pose: [7.0, 0.6, 0.0], movable: false}
  - {name: hi2, shape: box, size: [0.4, 1.2], pose: [7.0, 3.4, 0.0], movable: false}
  - {name: b2, shape: box, size: [0.4, 0.6], pose: [7.0, 2.0, 0.0], mass: 8.0}
