# A 50 kg box in a 1.2 m slot of a fixed wall: its friction (196 N) is more than two robots push
# (2 x 80 N), less than three; four robots wait in the corners of the start side.
name: slot_four_robots
workspace: {size: [6.0, 4.0]}
vehicle: {width: 1.0, start: [0.6, 2.0], goal: [5.4, 2.0]}
robots:
  - {name: r0, radius: 0.18, pose: [0.4, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [0.4, 3.5, 0.0]}
  - {name: r2, radius: 0.18, pose: [1.3, 0.4, 0.0]}
  - {name: r3, radius: 0.18, pose: [1.3, 3.6, 0.0]}
obstacles:
  - {name: lo, shape: box, size: [0.4, 1.4], pose: [3.0, 0.7, 0.0], movable: false}
  - {name: hi, shape: box, size: [0.4, 1.4], pose: [3.0, 3.3, 0.0], movable: false}
  - {name: b, shape: box, size: [0.5, 1.0], pose: [3.0, 2.0, 0.0], mass: 50.0}
