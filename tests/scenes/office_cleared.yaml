# The office (models/floorplans/office.svg) as one execution left it: both doors pushed into the
# offices. Its walls are pieces that touch; the corridor polyline once ran straight through one.
name: office_cleared
workspace:
  size: [8.0, 6.0]
vehicle:
  width: 0.8
  start: [0.8, 1.0]
  goal: [7.0, 1.0]
  goal_radius: 0.3
robots:
- name: r0
  radius: 0.18
  pose: [3.2, 4.3500000000000005, 0.0]
  max_speed: 0.5
  max_force: 80.0
- name: r1
  radius: 0.18
  pose: [4.8, 4.3500000000000005, 0.0]
  max_speed: 0.5
  max_force: 80.0
obstacles:
- name: wall_c1
  shape: box
  size: [1.5, 0.2]
  pose: [0.75, 3.6, 0.0]
  mass: 10.0
  movable: false
- name: wall_c2-1
  shape: box
  size: [1.2, 0.2]
  pose: [4.7, 3.6, 0.0]
  mass: 10.0
  movable: false
- name: wall_c2-2
  shape: box
  size: [1.4, 0.2]
  pose: [3.4, 3.6, 0.0]
  mass: 10.0
  movable: false
- name: wall_c2-3
  shape: box
  size: [0.2, 1.7]
  pose: [4.0, 2.65, 0.0]
  mass: 10.0
  movable: false
- name: wall_c4
  shape: box
  size: [1.5, 0.2]
  pose: [7.25, 3.6, 0.0]
  mass: 10.0
  movable: false
- name: wall_ab_low
  shape: box
  size: [0.2, 1.8]
  pose: [4.0, 0.9, 0.0]
  mass: 10.0
  movable: false
- name: wall_s1
  shape: box
  size: [3.0, 0.2]
  pose: [1.5, 5.1, 0.0]
  mass: 10.0
  movable: false
- name: wall_s2
  shape: box
  size: [4.0, 0.2]
  pose: [6.0, 5.1, 0.0]
  mass: 10.0
  movable: false
- name: storage_divider
  shape: box
  size: [0.2, 0.8]
  pose: [6.0, 5.6, 0.0]
  mass: 10.0
  movable: false
- name: desk-1
  shape: box
  size: [0.5, 0.6]
  pose: [0.25, 3.2, 0.0]
  mass: 10.0
  movable: false
- name: desk-2
  shape: box
  size: [1.2, 0.5]
  pose: [0.6, 2.65, 0.0]
  mass: 10.0
  movable: false
- name: cabinet
  shape: polygon
  vertices:
  - [0.35, 0.0]
  - [0.175, 0.303]
  - [-0.175, 0.303]
  - [-0.35, 0.0]
  - [-0.175, -0.303]
  - [0.175, -0.303]
  pose: [7.4, 3.0, 0.0]
  mass: 10.0
  movable: false
- name: door_a
  shape: box
  size: [1.0, 0.5]
  pose: [2.47849126008308, 1.9980605881947868, 0.7589792166084856]
  mass: 6.0
  movable: true
- name: door_b
  shape: box
  size: [1.0, 0.5]
  pose: [6.518576006361144, 2.691526750215306, 0.324887499999461]
  mass: 8.0
  movable: true
- name: chair
  shape: cylinder
  radius: 0.25
  pose: [3.150170825957054, 1.6460303561413892, 0.9171938082648305]
  mass: 5.0
  movable: true
- name: cart
  shape: box
  size: [0.6, 0.4]
  pose: [5.0, 1.8, 0.34906585]
  mass: 7.0
  movable: true
physics:
  mu_ground: 0.4
  mu_contact: 0.5
  mu_obstacle: 0.3
  gravity: 9.81
