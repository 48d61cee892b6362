# The paper's real-environment test (section V-B): a corridor of a university building,
# one home and one goal. Chairs are put on the robot's path (they stay for the whole task,
# so the robot meets them on the way out and again on the way back) and people walk in
# front of the robot, after a learning phase of 100 clean runs (after_tasks). One extra box sometimes appears only after the robot reached its
# goal: the "extra unknown obstacles on the way back" that made the paper's mechanism fail
# and that the auxiliary history corrects. Deadlines are drawn in [TAT - 30 s, TAT + 30 s]
# once ten clean runs exist, as in the paper.
name: corridor
environment: corridor-floor-2
time_zone: UTC
start: "2024-03-04T08:00:00Z"
time_step_s: 0.05
bounds: {min: [0, 0], max: [26, 14]}
walls:
  # The main corridor, 2.4 m wide, from x = 0 to x = 24.
  - {from: [0, 0], to: [26, 0], thickness: 0.15}
  - {from: [0, 2.4], to: [21.6, 2.4], thickness: 0.15}
  - {from: [0, 0], to: [0, 2.4], thickness: 0.15}
  # The wing going north at the east end, 2.4 m wide.
  - {from: [26, 0], to: [26, 14], thickness: 0.15}
  - {from: [21.6, 2.4], to: [21.6, 14], thickness: 0.15}
  - {from: [21.6, 14], to: [26, 14], thickness: 0.15}
  - {from: [24.0, 4.8], to: [24.0, 14], thickness: 0.15}
shelves:
  # Known furniture along the walls: a bench, a cabinet, a water fountain.
  - {name: bench, center: [6.0, 0.3], size: [1.6, 0.45]}
  - {name: cabinet, center: [14.0, 2.1], size: [1.2, 0.45]}
  - {name: fountain, center: [25.7, 7.0], size: [0.45, 0.6]}
stations:
  - {name: lab, position: [1.0, 1.2], heading_deg: 0}
  - {name: office, position: [22.8, 12.8], heading_deg: 90}
robot_defaults:
  nav_speed_mps: 0.4
  loaded_speed_mps: 0.4
robots:
  - {name: pioneer-1, home: lab}
fixed_obstacles:
  - name: chair-1
    size: [0.5, 0.5]
    candidates: [[4.0, 1.2], [4.5, 0.9, 20], [9.0, 1.5], [11.0, 1.0, -15]]
    probability: 0.4
    redraw: task_start
    after_tasks: 100
  - name: chair-2
    size: [0.5, 0.5]
    candidates: [[16.5, 1.4], [18.0, 0.9, 10], [22.8, 6.5], [22.6, 9.0, 30]]
    probability: 0.35
    redraw: task_start
    after_tasks: 100
  - name: box-on-return
    size: [0.6, 0.4]
    candidates: [[20.0, 1.2], [22.8, 4.0]]
    probability: 0.12
    redraw: goal_reached
    after_tasks: 100
moving_obstacles:
  - name: student
    kind: person
    count: 1
    # Doors along the corridor and the wing (people stop in doorways, not mid-corridor).
    points: [[2.5, 1.95], [8.0, 0.5], [12.0, 1.95], [17.5, 0.5], [22.1, 6.0], [23.5, 9.5], [22.1, 11.0]]
    speed_mps: [1.0, 1.4]
    pause_s: [2, 15]
    after_tasks: 100
activity:
  - {from: "10:00", to: "10:30", factor: 2.0}   # coffee break
  - {from: "12:00", to: "13:30", factor: 3.0}   # lunch
tasks:
  routes:
    - {home: lab, goal: office}
  idle_s: [5, 20]
  goal_dwell_s: [3, 6]
  deadline: {policy: relative_to_tat, offset_s: [-30, 30], min_history: 10, fallback_s: 180}
