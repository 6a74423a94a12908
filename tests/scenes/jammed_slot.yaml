# A box jammed in the only slot between two fixed obstacles (it touches both): it borders no frontier
# gap of its own; pushed out of the slot (and then aside), it opens the corridor.
name: jammed_slot
workspace: {size: [6.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [5.0, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.5, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.5, 3.5, 0.0]}
obstacles:
  - {name: lo, shape: box, size: [0.6, 1.5], pose: [3.0, 0.75, 0.0], movable: false}
  - {name: hi, shape: box, size: [0.6, 1.5], pose: [3.0, 3.25, 0.0], movable: false}
  - {name: box, shape: box, size: [0.6, 1.0], pose: [3.0, 2.0, 0.0], mass: 5.0}
