# A room of another kind (benchmarks/bench_foreign_rooms.py, seed 12, 59fc6be): a wall in pieces with doorways.
# After the one push, door3 stands 18.8 mm from the vehicle's corridor, which the clearance graph recorded
# with a 2 cm margin: the check after parking once took it for an obstacle moved in (and recursed).
name: door_beside_the_corridor
workspace:
  size: [7.225281933082556, 7.12258673751197]
vehicle:
  width: 0.8
  start: [0.5, 3.561293368755985]
  goal: [6.725281933082556, 3.561293368755985]
  goal_radius: 0.3
robots:
- name: r0
  radius: 0.1946169488567171
  pose: [0.3, 0.4, 0.0]
  max_speed: 0.5
  max_force: 117.53922750138813
- name: r1
  radius: 0.1513179075581661
  pose: [0.35, 3.561293368755985, 0.0]
  max_speed: 0.5
  max_force: 72.42508061181873
- name: r2
  radius: 0.1815333389664585
  pose: [0.4, 6.72258673751197, 0.0]
  max_speed: 0.5
  max_force: 72.99480820260544
obstacles:
- name: w0
  shape: box
  size: [0.2, 1.4906876116702037]
  pose: [4.393839919780855, 0.7453438058351018, 0.0]
  mass: 10.0
  movable: false
- name: w1
  shape: box
  size: [0.2, 1.1998974989066626]
  pose: [4.393839919780855, 2.090636361123535, 0.0]
  mass: 10.0
  movable: false
- name: w2
  shape: box
  size: [0.2, 0.7601616209286219]
  pose: [4.393839919780855, 3.0706659210411775, 0.0]
  mass: 10.0
  movable: false
- name: door3
  shape: box
  size: [0.3, 0.9792012140934793]
  pose: [4.393839919780855, 3.990347338552228, 0.0]
  mass: 7.6165592441988625
  movable: true
- name: w4
  shape: box
  size: [0.2, 0.987336171080803]
  pose: [4.393839919780855, 5.659646643170655, 0.0]
  mass: 10.0
  movable: false
- name: w5
  shape: box
  size: [0.2, 0.8087452157051421]
  pose: [4.393839919780855, 6.557687336563627, 0.0]
  mass: 10.0
  movable: false
- name: w6
  shape: box
  size: [0.2, 0.1605267930957721]
  pose: [4.393839919780855, 7.042323340964083, 0.0]
  mass: 10.0
  movable: false
- name: o0
  shape: cylinder
  radius: 0.19907655727771473
  pose: [1.3671398645364126, 5.670988996365832, 1.147439516759185]
  mass: 22.45052307420199
  movable: true
- name: o1
  shape: box
  size: [0.6010137718240662, 0.7276237447774727]
  pose: [1.5604661280945191, 2.7669631745935526, -0.45702086253322793]
  mass: 31.411249167336145
  movable: true
- name: o2
  shape: box
  size: [0.5423660163539528, 0.4668213483133956]
  pose: [6.350126730229111, 2.04334387168859, 0.8068005968345475]
  mass: 8.214036641186297
  movable: true
- name: o3
  shape: cylinder
  radius: 0.2627224789158291
  pose: [5.738611441497711, 6.0929018531708, -0.8394014626591146]
  mass: 23.43720722939157
  movable: true
- name: o4
  shape: box
  size: [0.589946102108701, 0.6847976822383534]
  pose: [0.8470182811846367, 1.1001038502668288, -1.3949946878897739]
  mass: 6.2076892196386275
  movable: true
- name: o5
  shape: box
  size: [0.34173223656092594, 0.3551083171860554]
  pose: [5.780599527028186, 1.6701742189325974, -0.35405168143066224]
  mass: 32.05908566853519
  movable: true
physics:
  mu_ground: 0.4
  mu_contact: 0.5
  mu_obstacle: 0.3
  gravity: 9.81
