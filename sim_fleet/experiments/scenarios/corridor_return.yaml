# The auxiliary mechanism's test (paper IV and the end of V-B): the corridor of
# corridor.yaml, with two boxes that are put on the robot's way back once it has reached
# its goal (redraw: goal_reached), so that the robot meets more fixed obstacles on the way
# back than on the way out and the formula's assumption (the same obstacles both ways)
# fails. The experiment takes the boxes away again at each task start (it redraws them at
# 04:59:30, outside their appear window, where a draw always comes out absent), and sets
# when the chairs, the person and the boxes first appear (after_tasks), so that a clean
# learning phase and a phase without the boxes come first.
name: corridor_return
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
  - name: return-box-1
    size: [0.6, 0.4]
    candidates: [[22.8, 8.0], [22.8, 5.6, 10]]
    probability: 0.9
    redraw: goal_reached
    appear_at: "05:00"
    disappear_at: "04:59"
    after_tasks: 150
  - name: return-box-2
    size: [0.6, 0.4]
    candidates: [[16.0, 1.2], [12.2, 1.3, -10]]
    probability: 0.9
    redraw: goal_reached
    appear_at: "05:00"
    disappear_at: "04:59"
    after_tasks: 150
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
