name: hardware_5x6
workspace:
  size: [5.0, 6.0]
vehicle:
  width: 0.8
  start: [3.337, 0.5]
  goal: [2.238, 5.5]
  goal_radius: 0.3
robots:
- name: r0
  radius: 0.18
  pose: [0.759, 0.9683, 0.0]
  max_speed: 0.5
  max_force: 80.0
- name: r1
  radius: 0.18
  pose: [0.3462, 0.7114, 0.0]
  max_speed: 0.5
  max_force: 80.0
obstacles:
- name: o0
  shape: box
  size: [1.079, 0.643]
  pose: [4.2648, 4.0812, -2.0903]
  mass: 10.9
  movable: true
- name: o1
  shape: box
  size: [1.161, 0.75]
  pose: [3.7629, 2.1907, 2.8223]
  mass: 7.08
  movable: true
- name: o2
  shape: box
  size: [1.023, 0.776]
  pose: [1.8503, 1.0401, 1.8481]
  mass: 6.69
  movable: true
- name: o3
  shape: box
  size: [1.111, 0.673]
  pose: [1.2844, 4.3563, -1.1573]
  mass: 8.36
  movable: true
- name: o4
  shape: box
  size: [1.188, 0.616]
  pose: [2.7529, 3.9257, 2.6788]
  mass: 11.72
  movable: true
- name: o5
  shape: box
  size: [1.035, 0.718]
  pose: [2.5619, 2.4852, -0.1331]
  mass: 11.97
  movable: true
physics:
  mu_ground: 0.4
  mu_contact: 0.5
  mu_obstacle: 0.3
  gravity: 9.81
