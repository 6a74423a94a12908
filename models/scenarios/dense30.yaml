name: dense30
workspace:
  size: [8.0, 5.0]
vehicle:
  width: 1.0
  start: [0.6, 2.146]
  goal: [7.4, 2.076]
  goal_radius: 0.3
robots:
- name: r0
  radius: 0.18
  pose: [1.4383, 4.1434, 0.0]
  max_speed: 0.5
  max_force: 80.0
- name: r1
  radius: 0.18
  pose: [1.5672, 0.7128, 0.0]
  max_speed: 0.5
  max_force: 80.0
obstacles:
- name: o0
  shape: cylinder
  radius: 0.232
  pose: [4.7659, 4.5329, -1.8765]
  mass: 9.28
  movable: true
- name: o1
  shape: box
  size: [0.492, 0.458]
  pose: [5.9355, 4.4272, 2.1339]
  mass: 6.32
  movable: true
- name: o2
  shape: box
  size: [0.789, 0.355]
  pose: [5.5812, 2.5221, -2.6843]
  mass: 11.24
  movable: true
- name: o3
  shape: box
  size: [0.678, 0.303]
  pose: [6.8532, 0.51, 0.2902]
  mass: 14.72
  movable: true
- name: o4
  shape: box
  size: [0.6, 0.436]
  pose: [5.2939, 3.2692, -1.8091]
  mass: 13.06
  movable: true
- name: o5
  shape: box
  size: [0.474, 0.329]
  pose: [6.4929, 3.2651, -1.3963]
  mass: 8.31
  movable: true
- name: o6
  shape: box
  size: [0.564, 0.328]
  pose: [3.2962, 1.1778, 2.4776]
  mass: 5.75
  movable: true
- name: o7
  shape: polygon
  vertices:
  - [0.3851, 0.0826]
  - [0.2514, 0.3032]
  - [-0.2671, 0.2894]
  - [-0.3849, 0.0835]
  - [-0.1837, -0.3484]
  - [0.1465, -0.3656]
  pose: [3.4614, 2.6754, -0.3666]
  mass: 8.81
  movable: true
- name: o8
  shape: box
  size: [0.592, 0.46]
  pose: [5.9301, 0.9348, -2.5583]
  mass: 7.5
  movable: true
- name: o9
  shape: cylinder
  radius: 0.291
  pose: [7.2547, 3.1225, -0.4674]
  mass: 11.48
  movable: true
- name: o10
  shape: polygon
  vertices:
  - [0.3765, -0.12]
  - [0.1693, 0.357]
  - [-0.3618, 0.1588]
  - [-0.3578, -0.1677]
  - [0.23, -0.3213]
  pose: [3.6688, 1.8346, 0.0533]
  mass: 11.14
  movable: true
- name: o11
  shape: box
  size: [0.697, 0.315]
  pose: [1.6518, 1.5752, 1.2566]
  mass: 14.3
  movable: true
- name: o12
  shape: box
  size: [0.715, 0.388]
  pose: [4.0204, 3.8902, -1.6832]
  mass: 12.3
  movable: true
- name: o13
  shape: box
  size: [0.411, 0.52]
  pose: [2.5763, 0.3196, 0.3005]
  mass: 11.91
  movable: true
- name: o14
  shape: polygon
  vertices:
  - [0.3831, 0.0791]
  - [0.0909, 0.3805]
  - [-0.3662, -0.1376]
  - [0.1213, -0.3719]
  pose: [4.9424, 2.0038, -0.6085]
  mass: 7.25
  movable: true
- name: o15
  shape: box
  size: [0.786, 0.501]
  pose: [1.5516, 2.8177, -2.3702]
  mass: 6.19
  movable: true
- name: o16
  shape: box
  size: [0.682, 0.336]
  pose: [4.1795, 2.1553, 2.0049]
  mass: 14.89
  movable: true
- name: o17
  shape: box
  size: [0.518, 0.444]
  pose: [2.338, 0.8117, 0.252]
  mass: 10.97
  movable: true
- name: o18
  shape: box
  size: [0.61, 0.376]
  pose: [3.0065, 3.1034, 0.8588]
  mass: 6.9
  movable: true
- name: o19
  shape: box
  size: [0.501, 0.353]
  pose: [4.6041, 0.7191, -3.0672]
  mass: 8.83
  movable: true
- name: o20
  shape: box
  size: [0.406, 0.533]
  pose: [3.7872, 0.4732, -2.7093]
  mass: 11.13
  movable: true
- name: o21
  shape: box
  size: [0.733, 0.41]
  pose: [6.1838, 2.3723, -2.4119]
  mass: 11.92
  movable: true
- name: o22
  shape: box
  size: [0.405, 0.322]
  pose: [4.9118, 2.7103, -0.9053]
  mass: 11.02
  movable: true
- name: o23
  shape: box
  size: [0.795, 0.347]
  pose: [2.1267, 3.4404, 2.354]
  mass: 12.65
  movable: true
- name: o24
  shape: box
  size: [0.461, 0.427]
  pose: [2.4486, 1.8885, -1.2614]
  mass: 11.78
  movable: true
- name: o25
  shape: box
  size: [0.492, 0.334]
  pose: [3.0372, 0.8137, 2.4322]
  mass: 11.64
  movable: true
- name: o26
  shape: cylinder
  radius: 0.234
  pose: [2.2746, 4.6978, -2.2132]
  mass: 7.62
  movable: true
- name: o27
  shape: box
  size: [0.584, 0.597]
  pose: [2.6807, 4.0695, 1.2072]
  mass: 11.89
  movable: true
- name: o28
  shape: polygon
  vertices:
  - [0.3, -0.1235]
  - [-0.012, 0.3242]
  - [-0.3243, -0.011]
  - [0.0306, -0.323]
  pose: [5.8107, 1.8876, 0.2266]
  mass: 7.18
  movable: true
- name: o29
  shape: cylinder
  radius: 0.209
  pose: [6.0801, 0.4683, -2.774]
  mass: 11.79
  movable: true
physics:
  mu_ground: 0.4
  mu_contact: 0.5
  mu_obstacle: 0.3
  gravity: 9.81
