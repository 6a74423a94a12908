# Obstacles, but a W-clear corridor already exists.
name: already_clear
workspace: {size: [8.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [7.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [2.2, 0.4, 0.0]}
obstacles:
  - {name: a, shape: box, size: [0.6, 0.6], pose: [3.0, 0.6, 0.0], mass: 6.0}
  - {name: b, shape: box, size: [0.6, 0.6], pose: [5.0, 3.4, 0.0], mass: 6.0}
