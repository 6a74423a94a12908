# A hall 1.2 m wide and hardly longer than the vehicle's way, the corridor already clear; r0 stands
# in the vehicle's way and no spot in the hall is off the vehicle's swept corridor (R + r + 5 cm =
# 0.5 m from its centre line, beyond its ends too): it cannot park, the vehicle must not be sent.
name: narrow_hall
workspace: {size: [3.9, 1.2]}
vehicle: {width: 0.6, start: [0.4, 0.6], goal: [3.5, 0.6]}
robots:
  - {name: r0, radius: 0.15, pose: [2.0, 0.3, 0.0]}
obstacles:
  - {name: peg, shape: cylinder, radius: 0.05, pose: [3.82, 0.08, 0.0]}
