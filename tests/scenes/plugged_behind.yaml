# A wall with one doorway, plugged by a light box; right behind the doorway a heavy box closes the
# way on (with the first box gone the passage past it is 0.8 m, W + margin is 1.1 m). The two cannot
# be pushed as one (8 + 36 kg: 173 N of floor friction, two robots push 160 N): two pushes, the door
# then the box behind it.
name: plugged_behind
workspace: {size: [9.0, 5.0]}
vehicle: {width: 1.0, start: [1.0, 2.5], goal: [8.0, 1.2]}
robots:
  - {name: r0, radius: 0.18, pose: [2.0, 1.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [2.0, 3.8, 0.0]}
obstacles:
  - {name: wall_lo, shape: box, size: [0.2, 2.6], pose: [3.0, 1.3, 0.0], movable: false}
  - {name: door, shape: box, size: [0.8, 1.2], pose: [3.0, 3.8, 0.0], mass: 8.0}
  - {name: behind, shape: box, size: [0.6, 2.2], pose: [4.2, 3.8, 0.0], mass: 36.0}
