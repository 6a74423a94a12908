# Two ways out of the start's pocket: a light box near the robots opens only a closed chamber (a
# dead end), a heavier one farther away opens the way to the goal. The presearch (cost to go beyond
# the gap) ranks the second first; without it the search tries the dead end first.
name: dead_end
workspace: {size: [8.0, 4.0]}
vehicle: {width: 0.8, start: [1.2, 2.8], goal: [7.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [0.9, 1.9, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.6, 1.9, 0.0]}
obstacles:
  - {name: wall_v, shape: box, size: [0.2, 2.4], pose: [3.0, 1.2, 0.0], movable: false}
  - {name: wall_h1, shape: box, size: [0.9, 0.2], pose: [0.45, 1.3, 0.0], movable: false}
  - {name: wall_h2, shape: box, size: [1.3, 0.2], pose: [2.25, 1.3, 0.0], movable: false}
  - {name: door_goal, shape: box, size: [0.6, 0.6], pose: [3.0, 3.3, 0.0], mass: 8.0}
  - {name: door_dead, shape: box, size: [0.5, 0.4], pose: [1.25, 1.3, 0.0], mass: 3.0}
