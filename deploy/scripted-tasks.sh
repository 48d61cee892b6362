#!/usr/bin/env bash
# Prints the agent stream (JSON Lines, see robot_agent/README.md) of N scripted tasks of one
# robot on the route dock -> shelf-12 of warehouse-a: about 42 s out and 60 s back, an
# occasional box on the way out (met again on the way back, or not), an occasional person,
# deadlines drawn around the usual total time. For demos; the simulated fleet is the real
# exercise.
# Usage: deploy/scripted-tasks.sh ROBOT_NUMBER TASKS [SEED]
set -euo pipefail
robot="${1:?robot number}"
tasks="${2:?number of tasks}"
seed="${3:-$robot}"
awk -v robot="$robot" -v tasks="$tasks" -v seed="$seed" '
function gauss() { return sqrt(-2 * log(1 - rand())) * cos(6.283185307 * rand()) }
BEGIN {
  srand(seed * 7919 + 17)
  t = 1765530000 + robot * 37
  for (i = 1; i <= tasks; i++) {
    id = sprintf("demo-r%d-%03d", robot, i)
    pace = 1 + 0.02 * gauss()               # this run is a little slower or faster both ways
    pt = 42.5 * pace + 0.4 * gauss()
    rt = 60.0 * pace + 0.5 * gauss()
    box_out = (rand() < 0.2); box_back = box_out ? (rand() < 0.8) : (rand() < 0.05)
    person = (rand() < 0.15)
    if (box_out) pt += 7.0 + gauss()
    if (person) pt += 1.5
    if (box_back) rt += 7.0 + gauss()
    dl = 102.5 + 9.0 * (rand() - 0.5) + (box_out ? 7 : 0)
    printf "{\"type\":\"task\",\"time\":%.3f,\"task_id\":\"%s\",\"environment\":\"warehouse-a\",", t, id
    printf "\"home\":{\"name\":\"dock\",\"x\":0.0,\"y\":0.0},\"goal\":{\"name\":\"shelf-12\",\"x\":30.0,\"y\":12.0},"
    printf "\"deadline_s\":%.2f,\"known_obstacles\":[{\"x\":10.0,\"y\":4.0},{\"x\":20.0,\"y\":8.0}]}\n", dl
    printf "{\"type\":\"pose\",\"time\":%.3f,\"x\":0.5,\"y\":0.2,\"heading\":0.38,\"velocity\":0.7}\n", t + 1
    if (box_out) printf "{\"type\":\"obstacle\",\"time\":%.3f,\"id\":1,\"moving\":false,\"x\":9.0,\"y\":3.6,\"avoidance_time_s\":7.0}\n", t + 15
    if (person) printf "{\"type\":\"obstacle\",\"time\":%.3f,\"id\":2,\"moving\":true,\"x\":17.0,\"y\":6.8,\"avoidance_time_s\":1.5}\n", t + 25
    printf "{\"type\":\"pose\",\"time\":%.3f,\"x\":30.0,\"y\":12.0,\"heading\":0.38,\"velocity\":0.0}\n", t + pt
    printf "{\"type\":\"status\",\"time\":%.3f,\"status\":\"goal_reached\"}\n", t + pt
    printf "{\"type\":\"status\",\"time\":%.3f,\"status\":\"leaving_goal\"}\n", t + pt + 0.1
    if (box_back) printf "{\"type\":\"obstacle\",\"time\":%.3f,\"id\":3,\"moving\":false,\"x\":9.2,\"y\":3.7,\"avoidance_time_s\":7.0}\n", t + pt + 30
    printf "{\"type\":\"pose\",\"time\":%.3f,\"x\":0.0,\"y\":0.0,\"heading\":3.52,\"velocity\":0.0}\n", t + pt + rt
    printf "{\"type\":\"status\",\"time\":%.3f,\"status\":\"home_reached\"}\n", t + pt + rt
    t += pt + rt + 20 + 10 * rand()
  }
}'
