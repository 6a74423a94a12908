# two_gates_four_robots with the second gate 1 m behind the first (pillars at x = 3 and x = 4): the
# two light boxes' pushes (r0 on b1 from the start side, r2 on b2 from beyond) pass 0.6 m apart, so
# close that their bodies could interact: grouping them takes one joint EvalSim rollout.
name: two_near_gates_four_robots
workspace: {size: [10.0, 4.0]}
vehicle: {width: 0.8, start: [0.6, 2.0], goal: [9.4, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [2.0, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [2.0, 3.5, 0.0]}
  - {name: r2, radius: 0.18, pose: [4.6, 0.9, 0.0]}
  - {name: r3, radius: 0.18, pose: [4.8, 3.5, 0.0]}
obstacles:
  - {name: lo1, shape: box, size: [0.4, 1.2], pose: [3.0, 0.6, 0.0], movable: false}
  - {name: hi1, shape: box, size: [0.4, 1.2], pose: [3.0, 3.4, 0.0], movable: false}
  - {name: b1, shape: box, size: [0.4, 0.6], pose: [3.0, 2.0, 0.0], mass: 8.0}
  - {name: lo2, shape: box, size: [0.4, 1.2], pose: [4.0, 0.6, 0.0], movable: false}
  - {name: hi2, shape: box, size: [0.4, 1.2], pose: [4.0, 3.4, 0.0], movable: false}
  - {name: b2, shape: box, size: [0.4, 0.6], pose: [4.0, 2.0, 0.0], mass: 8.0}
