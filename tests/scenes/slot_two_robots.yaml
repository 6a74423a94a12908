# A 30 kg box in a 1.2 m slot of a fixed wall: two robots push it, coming from opposite corners (their
# transits run at the same time).
name: slot_two_robots
workspace: {size: [6.0, 4.0]}
vehicle: {width: 1.0, start: [0.6, 2.0], goal: [5.4, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [0.5, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [0.5, 3.5, 0.0]}
obstacles:
  - {name: lo, shape: box, size: [0.4, 1.4], pose: [3.0, 0.7, 0.0], movable: false}
  - {name: hi, shape: box, size: [0.4, 1.4], pose: [3.0, 3.3, 0.0], movable: false}
  - {name: b, shape: box, size: [0.5, 1.0], pose: [3.0, 2.0, 0.0], mass: 30.0}
