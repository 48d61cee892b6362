# A warehouse floor: 20 Pioneer-class robots docked along the south wall, eleven racks in
# two blocks with aisles 2.8 m wide between them, a main aisle by the docks, a cross aisle
# and a top aisle. Pick stations stand in the aisles, packing stations on the east side.
# Pickers walk between the aisles, forklifts run along the top aisle, pallets and boxes are
# left in the aisles; there are more of them in the morning and afternoon peaks and fewer
# over lunch. Robots see one another as moving obstacles.
name: warehouse
environment: warehouse-a
time_zone: Europe/Lisbon
start: "2024-03-04T07:00:00Z"
utc_offset: "+00:00"
time_step_s: 0.05
bounds: {min: [0, 0], max: [50, 32]}
walls:
  - {from: [0, 0], to: [50, 0], thickness: 0.2}
  - {from: [50, 0], to: [50, 32], thickness: 0.2}
  - {from: [50, 32], to: [0, 32], thickness: 0.2}
  - {from: [0, 32], to: [0, 0], thickness: 0.2}
shelves:   # racks: 1.2 m deep, 8.5 m long, two blocks (y 7-15.5 and 18.5-27)
  - {name: rack-01s, center: [4, 11.25], size: [1.2, 8.5]}
  - {name: rack-01n, center: [4, 22.75], size: [1.2, 8.5]}
  - {name: rack-02s, center: [8, 11.25], size: [1.2, 8.5]}
  - {name: rack-02n, center: [8, 22.75], size: [1.2, 8.5]}
  - {name: rack-03s, center: [12, 11.25], size: [1.2, 8.5]}
  - {name: rack-03n, center: [12, 22.75], size: [1.2, 8.5]}
  - {name: rack-04s, center: [16, 11.25], size: [1.2, 8.5]}
  - {name: rack-04n, center: [16, 22.75], size: [1.2, 8.5]}
  - {name: rack-05s, center: [20, 11.25], size: [1.2, 8.5]}
  - {name: rack-05n, center: [20, 22.75], size: [1.2, 8.5]}
  - {name: rack-06s, center: [24, 11.25], size: [1.2, 8.5]}
  - {name: rack-06n, center: [24, 22.75], size: [1.2, 8.5]}
  - {name: rack-07s, center: [28, 11.25], size: [1.2, 8.5]}
  - {name: rack-07n, center: [28, 22.75], size: [1.2, 8.5]}
  - {name: rack-08s, center: [32, 11.25], size: [1.2, 8.5]}
  - {name: rack-08n, center: [32, 22.75], size: [1.2, 8.5]}
  - {name: rack-09s, center: [36, 11.25], size: [1.2, 8.5]}
  - {name: rack-09n, center: [36, 22.75], size: [1.2, 8.5]}
  - {name: rack-10s, center: [40, 11.25], size: [1.2, 8.5]}
  - {name: rack-10n, center: [40, 22.75], size: [1.2, 8.5]}
  - {name: rack-11s, center: [44, 11.25], size: [1.2, 8.5]}
  - {name: rack-11n, center: [44, 22.75], size: [1.2, 8.5]}
stations:
  - {name: dock-01, position: [5.0, 1.4], heading_deg: 90}
  - {name: dock-02, position: [6.5, 1.4], heading_deg: 90}
  - {name: dock-03, position: [8.0, 1.4], heading_deg: 90}
  - {name: dock-04, position: [9.5, 1.4], heading_deg: 90}
  - {name: dock-05, position: [11.0, 1.4], heading_deg: 90}
  - {name: dock-06, position: [12.5, 1.4], heading_deg: 90}
  - {name: dock-07, position: [14.0, 1.4], heading_deg: 90}
  - {name: dock-08, position: [15.5, 1.4], heading_deg: 90}
  - {name: dock-09, position: [17.0, 1.4], heading_deg: 90}
  - {name: dock-10, position: [18.5, 1.4], heading_deg: 90}
  - {name: dock-11, position: [20.0, 1.4], heading_deg: 90}
  - {name: dock-12, position: [21.5, 1.4], heading_deg: 90}
  - {name: dock-13, position: [23.0, 1.4], heading_deg: 90}
  - {name: dock-14, position: [24.5, 1.4], heading_deg: 90}
  - {name: dock-15, position: [26.0, 1.4], heading_deg: 90}
  - {name: dock-16, position: [27.5, 1.4], heading_deg: 90}
  - {name: dock-17, position: [29.0, 1.4], heading_deg: 90}
  - {name: dock-18, position: [30.5, 1.4], heading_deg: 90}
  - {name: dock-19, position: [32.0, 1.4], heading_deg: 90}
  - {name: dock-20, position: [33.5, 1.4], heading_deg: 90}
  - {name: pick-01, position: [6, 11.0], heading_deg: 90}
  - {name: pick-02, position: [10, 22.5], heading_deg: 90}
  - {name: pick-03, position: [14, 11.0], heading_deg: 90}
  - {name: pick-04, position: [18, 22.5], heading_deg: 90}
  - {name: pick-05, position: [22, 11.0], heading_deg: 90}
  - {name: pick-06, position: [26, 22.5], heading_deg: 90}
  - {name: pick-07, position: [30, 11.0], heading_deg: 90}
  - {name: pick-08, position: [34, 22.5], heading_deg: 90}
  - {name: pick-09, position: [38, 11.0], heading_deg: 90}
  - {name: pick-10, position: [42, 22.5], heading_deg: 90}
  - {name: pack-1, position: [47.5, 9.0], heading_deg: 0}
  - {name: pack-2, position: [47.5, 21.0], heading_deg: 0}
robot_defaults:
  nav_speed_mps: 0.6
  loaded_speed_mps: 0.5
  max_accel_mps2: 0.4
  max_turn_rate_dps: 90
robots:
  - {name: amr-01, home: dock-01}
  - {name: amr-02, home: dock-02}
  - {name: amr-03, home: dock-03}
  - {name: amr-04, home: dock-04}
  - {name: amr-05, home: dock-05}
  - {name: amr-06, home: dock-06}
  - {name: amr-07, home: dock-07}
  - {name: amr-08, home: dock-08}
  - {name: amr-09, home: dock-09}
  - {name: amr-10, home: dock-10}
  - {name: amr-11, home: dock-11}
  - {name: amr-12, home: dock-12}
  - {name: amr-13, home: dock-13}
  - {name: amr-14, home: dock-14}
  - {name: amr-15, home: dock-15}
  - {name: amr-16, home: dock-16}
  - {name: amr-17, home: dock-17}
  - {name: amr-18, home: dock-18}
  - {name: amr-19, home: dock-19}
  - {name: amr-20, home: dock-20}
fixed_obstacles:   # pallets and boxes left at the side of aisles and in the cross aisle
  - {name: box-01, size: [0.6, 0.5], candidates: [[5.25, 9.0], [6.75, 13.5], [5.25, 20.5], [6.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-02, size: [0.6, 0.5], candidates: [[9.25, 9.0], [10.75, 13.5], [9.25, 20.5], [10.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-03, size: [0.6, 0.5], candidates: [[13.25, 9.0], [14.75, 13.5], [13.25, 20.5], [14.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-04, size: [0.6, 0.5], candidates: [[17.25, 9.0], [18.75, 13.5], [17.25, 20.5], [18.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-05, size: [0.6, 0.5], candidates: [[21.25, 9.0], [22.75, 13.5], [21.25, 20.5], [22.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-06, size: [0.6, 0.5], candidates: [[25.25, 9.0], [26.75, 13.5], [25.25, 20.5], [26.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-07, size: [0.6, 0.5], candidates: [[29.25, 9.0], [30.75, 13.5], [29.25, 20.5], [30.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-08, size: [0.6, 0.5], candidates: [[33.25, 9.0], [34.75, 13.5], [33.25, 20.5], [34.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-09, size: [0.6, 0.5], candidates: [[37.25, 9.0], [38.75, 13.5], [37.25, 20.5], [38.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: box-10, size: [0.6, 0.5], candidates: [[41.25, 9.0], [42.75, 13.5], [41.25, 20.5], [42.75, 25.0]], probability: 0.25, redraw: interval, redraw_every_s: 600}
  - {name: pallet-1, size: [1.2, 1.0], candidates: [[8, 16.4], [12, 17.6], [10, 4.8]], probability: 0.3, appear_at: "07:30", disappear_at: "18:00", redraw: interval, redraw_every_s: 900}
  - {name: pallet-2, size: [1.2, 1.0], candidates: [[18, 16.4], [22, 17.6], [20, 4.8]], probability: 0.3, appear_at: "07:30", disappear_at: "18:00", redraw: interval, redraw_every_s: 900}
  - {name: pallet-3, size: [1.2, 1.0], candidates: [[28, 16.4], [32, 17.6], [30, 4.8]], probability: 0.3, appear_at: "07:30", disappear_at: "18:00", redraw: interval, redraw_every_s: 900}
  - {name: pallet-4, size: [1.2, 1.0], candidates: [[38, 16.4], [42, 17.6], [40, 4.8]], probability: 0.3, appear_at: "07:30", disappear_at: "18:00", redraw: interval, redraw_every_s: 900}
moving_obstacles:
  - name: picker
    kind: person
    count: 4
    points: [[6, 17], [10, 17], [14, 17], [18, 17], [22, 17], [26, 17], [30, 17], [34, 17], [38, 17], [42, 17], [14, 9], [30, 24], [22, 12], [38, 20], [47.5, 15]]
    speed_mps: [1.0, 1.4]
    pause_s: [5, 30]
    active_from: "07:00"
    active_to: "19:00"
  - name: forklift
    kind: forklift
    count: 1
    points: [[3, 29.5], [47, 29.5]]
    loop: true
    speed_mps: [1.2, 1.6]
    pause_s: [10, 30]
activity:
  - {from: "10:00", to: "12:00", factor: 2.0}
  - {from: "12:00", to: "13:00", factor: 0.5}
  - {from: "14:00", to: "16:00", factor: 1.8}
tasks:
  routes:
    - {home: [dock-01, dock-02, dock-03, dock-04, dock-05], goal: [pick-01, pick-02, pick-03, pick-04, pack-1]}
    - {home: [dock-06, dock-07, dock-08, dock-09, dock-10], goal: [pick-03, pick-04, pick-05, pick-06, pack-1]}
    - {home: [dock-11, dock-12, dock-13, dock-14, dock-15], goal: [pick-05, pick-06, pick-07, pick-08, pack-2]}
    - {home: [dock-16, dock-17, dock-18, dock-19, dock-20], goal: [pick-07, pick-08, pick-09, pick-10, pack-2]}
  idle_s: [10, 60]
  goal_dwell_s: [5, 15]
  abort_after_s: 1200
  deadline: {policy: relative_to_tat, offset_s: [-20, 40], min_history: 10, fallback_s: 240}
