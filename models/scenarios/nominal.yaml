name: nominal
workspace:
  size: [8.0, 5.0]
vehicle:
  width: 1.0
  start: [0.6, 3.036]
  goal: [7.4, 3.403]
  goal_radius: 0.3
robots:
- name: r0
  radius: 0.18
  pose: [0.4072, 4.614, 0.0]
  max_speed: 0.5
  max_force: 80.0
- name: r1
  radius: 0.18
  pose: [0.8611, 0.5406, 0.0]
  max_speed: 0.5
  max_force: 80.0
obstacles:
- name: o0
  shape: box
  size: [0.434, 0.47]
  pose: [1.8286, 4.4394, -1.251]
  mass: 4.21
  movable: true
- name: o1
  shape: box
  size: [0.759, 0.6]
  pose: [2.6273, 3.3334, -1.3623]
  mass: 11.65
  movable: true
- name: o2
  shape: box
  size: [0.735, 0.576]
  pose: [2.0658, 0.6311, 2.8811]
  mass: 17.68
  movable: true
- name: o3
  shape: box
  size: [0.499, 0.499]
  pose: [4.7206, 1.4204, -1.7589]
  mass: 5.04
  movable: true
- name: o4
  shape: box
  size: [0.534, 0.465]
  pose: [4.2031, 0.4658, 1.7344]
  mass: 11.57
  movable: true
- name: o5
  shape: box
  size: [0.636, 0.396]
  pose: [7.3853, 0.8575, -1.2955]
  mass: 6.43
  movable: true
- name: o6
  shape: box
  size: [0.876, 0.608]
  pose: [3.6506, 2.075, 2.2031]
  mass: 14.12
  movable: true
- name: o7
  shape: box
  size: [0.886, 0.55]
  pose: [6.2613, 4.2806, -1.264]
  mass: 13.22
  movable: true
- name: o8
  shape: box
  size: [0.62, 0.461]
  pose: [6.357, 2.5844, 0.0154]
  mass: 11.46
  movable: true
- name: o9
  shape: box
  size: [0.569, 0.316]
  pose: [2.7425, 1.7876, -2.9649]
  mass: 9.55
  movable: true
- name: o10
  shape: box
  size: [0.866, 0.527]
  pose: [3.3612, 3.5692, -0.9361]
  mass: 13.11
  movable: true
physics:
  mu_ground: 0.4
  mu_contact: 0.5
  mu_obstacle: 0.3
  gravity: 9.81
