# The paper's second static configuration (Table III, C2): one room, five known obstacles,
# one home and one goal, no unknown obstacles. The paper measured PT 41.22 / 44.23 / 45.78 s
# and TT 102.23 / 104.32 / 106.23 s (min / mean / max) in MobileSim with a Pioneer 3-DX.
# Its return leg takes about 40 % longer than the outbound one; it does not say why. Here
# that is a short stop at the goal and a slower return (loaded), which is what a transport
# task does. Navigation speed is well below the Pioneer's 1.6 m/s maximum, as in the paper.
name: paper_c2
environment: paper-room-c2
time_zone: UTC
start: "2024-03-04T08:00:00Z"
time_step_s: 0.05
bounds: {min: [0, 0], max: [14, 10]}
walls:
  - {from: [0, 0], to: [14, 0], thickness: 0.1}
  - {from: [14, 0], to: [14, 10], thickness: 0.1}
  - {from: [14, 10], to: [0, 10], thickness: 0.1}
  - {from: [0, 10], to: [0, 0], thickness: 0.1}
shelves:   # the five known obstacles
  - {name: o1, center: [3.2, 1.8], size: [1.2, 1.6]}
  - {name: o2, center: [6.0, 4.8], size: [2.8, 1.0]}
  - {name: o3, center: [9.2, 3.6], size: [1.0, 2.4]}
  - {name: o4, center: [10.8, 7.0], size: [1.6, 1.2]}
  - {name: o5, center: [4.0, 8.0], size: [2.0, 0.8]}
stations:
  - {name: home, position: [1.2, 1.2], heading_deg: 0}
  - {name: goal, position: [12.8, 8.8], heading_deg: 90}
robot_defaults:
  nav_speed_mps: 0.36
  loaded_speed_mps: 0.285
robots:
  - {name: pioneer-1, home: home}
tasks:
  routes:
    - {home: home, goal: goal}
  idle_s: [2, 4]
  goal_dwell_s: [3.5, 4.5]
  deadline: {policy: relative_to_tat, offset_s: [-10, 10], min_history: 10, fallback_s: 110}
