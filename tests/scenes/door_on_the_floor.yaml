# A fixed pier comes down from the top to y = 2.2; the way under it is plugged by a light box
# standing on the room's floor wall (0.8 m left above it, W + margin is 1.1 m), and a heavy box
# leans on its far face. Pushed away from the pier the light box cannot move at all (the wall is
# right under it), nor at 30 or 60 degrees down; only along the floor (into the heavy box, or back,
# which needs its far face) might it.
name: door_on_the_floor
workspace: {size: [8.0, 5.0]}
vehicle: {width: 1.0, start: [1.0, 2.5], goal: [7.0, 2.5]}
robots:
  - {name: r0, radius: 0.18, pose: [2.0, 1.0, 0.0]}
  - {name: r1, radius: 0.18, pose: [2.0, 4.0, 0.0]}
obstacles:
  - {name: pier, shape: box, size: [0.2, 2.8], pose: [4.0, 3.6, 0.0], movable: false}
  - {name: door, shape: box, size: [0.6, 1.4], pose: [4.0, 0.7, 0.0], mass: 8.0}
  - {name: heavy, shape: box, size: [0.6, 0.8], pose: [4.6, 1.1, 0.0], mass: 36.0}
