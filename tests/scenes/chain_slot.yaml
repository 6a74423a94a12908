# A box (15 kg) in a slot of a fixed wall can leave it only along the slot, and only forward: its
# far face has a second box (15 kg) right behind it, so the near side's robot pushes both (118 N of
# floor friction; one robot pushes 80 N) and the far side's robot cannot reach the first box.
# The box behind it has to go first, off its way (one robot pushes it alone).
name: chain_slot
workspace: {size: [7.0, 5.0]}
vehicle: {width: 1.0, start: [1.0, 2.35], goal: [6.0, 1.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.5, 3.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [5.0, 3.5, 0.0]}
obstacles:
  - {name: wall_lo, shape: box, size: [0.6, 1.6], pose: [3.0, 0.8, 0.0], movable: false}
  - {name: wall_hi, shape: box, size: [0.6, 1.9], pose: [3.0, 4.05, 0.0], movable: false}
  - {name: plug, shape: box, size: [0.6, 0.9], pose: [3.0, 2.35, 0.0], mass: 15.0}
  - {name: behind, shape: box, size: [0.6, 0.9], pose: [3.75, 2.35, 0.0], mass: 15.0}
