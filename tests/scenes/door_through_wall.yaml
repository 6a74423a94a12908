# A room from another generator (walls in pieces, mixed obstacles, robots of unequal radius and force):
# a wall across x = 5.26 in six pieces, its one doorway plugged by a movable door. Pushed through the
# doorway, the door ends beside it, where the next frontier gap (door - wall piece) already has its
# far side joined to the start's face at W + margin. Rollouts of that gap "succeeded" standing still
# (a passage test true before the push), their lanes stopped there, and the search ran out of its
# 40 s on 571 of them. Now: such a test does not count and such a gap is not expanded.
name: door_through_wall
workspace:
  size: [9.6737, 6.3593]
vehicle:
  width: 0.8
  start: [0.5, 3.1796]
  goal: [9.1737, 3.1796]
  goal_radius: 0.3
robots:
- name: r0
  radius: 0.2102
  pose: [0.3, 0.4, 0.0]
  max_speed: 0.5
  max_force: 79.3636
- name: r1
  radius: 0.1751
  pose: [0.35, 5.9593, 0.0]
  max_speed: 0.5
  max_force: 68.5878
obstacles:
- name: w0
  shape: box
  size: [0.2, 0.6384]
  pose: [5.2607, 0.3192, 0.0]
  mass: 10.0
  movable: false
- name: w1
  shape: box
  size: [0.2, 1.2514]
  pose: [5.2607, 1.2641, 0.0]
  mass: 10.0
  movable: false
- name: w2
  shape: box
  size: [0.2, 0.8912]
  pose: [5.2607, 2.3354, 0.0]
  mass: 10.0
  movable: false
- name: w3
  shape: box
  size: [0.2, 0.9392]
  pose: [5.2607, 3.2506, 0.0]
  mass: 10.0
  movable: false
- name: door4
  shape: box
  size: [0.3, 1.3202]
  pose: [5.2607, 4.5522, 0.0]
  mass: 11.8368
  movable: true
- name: w5
  shape: box
  size: [0.2, 1.0969]
  pose: [5.2607, 5.8108, 0.0]
  mass: 10.0
  movable: false
- name: o0
  shape: box
  size: [0.7720, 0.8474]
  pose: [8.7927, 4.6330, -2.9870]
  mass: 28.3719
  movable: true
- name: o1
  shape: box
  size: [0.3531, 0.5645]
  pose: [1.1207, 2.7197, 0.4586]
  mass: 20.4314
  movable: true
- name: o2
  shape: box
  size: [0.3802, 0.8670]
  pose: [7.3706, 2.1281, 0.7462]
  mass: 14.7645
  movable: true
- name: o3
  shape: box
  size: [0.4548, 0.3195]
  pose: [6.1912, 5.3538, 0.1096]
  mass: 21.3789
  movable: true
- name: o4
  shape: box
  size: [0.7736, 0.8549]
  pose: [2.2995, 3.6852, 1.4597]
  mass: 8.8569
  movable: true
- name: o5
  shape: box
  size: [0.4263, 0.8921]
  pose: [8.7786, 1.7255, 2.8004]
  mass: 33.5201
  movable: true
- name: o6
  shape: box
  size: [0.3088, 0.4109]
  pose: [0.9869, 4.0751, 2.8636]
  mass: 6.8809
  movable: true
- name: o7
  shape: box
  size: [0.8764, 0.7090]
  pose: [1.9441, 2.5460, -1.2785]
  mass: 6.6672
  movable: true
- name: o8
  shape: box
  size: [0.8782, 0.3558]
  pose: [3.1568, 1.1486, -1.3670]
  mass: 27.5511
  movable: true
- name: o9
  shape: box
  size: [0.6386, 0.4993]
  pose: [6.9485, 3.7990, -2.4129]
  mass: 31.7196
  movable: true
- name: o10
  shape: box
  size: [0.4761, 0.3940]
  pose: [7.0837, 0.8603, -1.0681]
  mass: 26.2335
  movable: true
- name: o11
  shape: box
  size: [0.7609, 0.6790]
  pose: [3.8742, 2.0751, 1.3521]
  mass: 27.8162
  movable: true
physics:
  mu_ground: 0.4
  mu_contact: 0.5
  mu_obstacle: 0.3
  gravity: 9.81
