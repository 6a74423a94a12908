# A fixed wall across the whole room: no push can open a corridor.
name: walled_off
workspace: {size: [8.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [7.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [2.2, 1.2, 0.0]}
  - {name: r1, radius: 0.18, pose: [2.2, 2.8, 0.0]}
obstacles:
  - {name: barrier, shape: box, size: [0.2, 4.0], pose: [4.0, 2.0, 0.0], movable: false}
  - {name: box, shape: box, size: [0.6, 0.6], pose: [2.5, 2.0, 0.0], mass: 6.0}
