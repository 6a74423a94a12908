# A wall of three fixed pieces with one doorway (y 1.4-2.6), a box in it with 5 cm to spare on each
# side: it cannot go sideways; pushed through the door into the next room, the corridor opens.
# (A doorway only W + 0.2 m wide is passed by the planned corridor, but the vehicle, at its force
# limit, touched a jamb on its drive: 1.2 m here.)
name: doorway_box
workspace: {size: [7.0, 4.0]}
vehicle: {width: 0.8, start: [1.0, 2.0], goal: [6.0, 1.0]}
robots:
  - {name: r0, radius: 0.18, pose: [1.5, 0.5, 0.0]}
  - {name: r1, radius: 0.18, pose: [1.5, 3.5, 0.0]}
obstacles:
  - {name: wall_a, shape: box, size: [0.2, 0.8], pose: [3.0, 0.4, 0.0], movable: false}
  - {name: wall_b, shape: box, size: [0.2, 0.6], pose: [3.0, 1.1, 0.0], movable: false}
  - {name: wall_c, shape: box, size: [0.2, 1.4], pose: [3.0, 3.3, 0.0], movable: false}
  - {name: door, shape: box, size: [0.6, 1.1], pose: [3.0, 2.0, 0.0], mass: 6.0}
