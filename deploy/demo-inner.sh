#!/usr/bin/env bash
# The demo's main job, run by deploy/demo.sh inside a throwaway PostgreSQL (PG* variables
# are set by pg_virtualenv). Not meant to be run on its own.
#
# 1. Histories in PostgreSQL: a generated history, predictions with every term.
# 2. punctual-service, punctual-monitor and four scripted punctual-agent robots over DDS.
# 3. The simulated warehouse over the full stack: punctual-service (PostgreSQL behind it),
#    punctual-monitor and punctual-dashboard (the web page, with the warehouse's map from
#    punctual-sim --export-map) in the background, punctual-sim's 20 robots publishing over
#    DDS; the per-task CSV, the SVG picture, the map and the logs go to a demo folder.
#
# Environment: PUNCTUAL_BIN (binaries), PUNCTUAL_HERE (repository), DEMO_TASKS (default
# 1000), DEMO_SEED (default 1), DEMO_OUT (default a new folder under /tmp),
# DEMO_DASHBOARD (where the dashboard listens, default 127.0.0.1:8090; "off": none),
# DEMO_PACE (simulated seconds per second, default 0: as fast as it runs; 4 is good to
# watch), DEMO_HOLD_S (seconds the dashboard stays up after the run, default 0).
set -euo pipefail
bin="${PUNCTUAL_BIN:?run deploy/demo.sh}"
here="${PUNCTUAL_HERE:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"

echo "== Histories in PostgreSQL: generated runs of three routes, predictions with every term"
"$bin/punctual-history" demo --records 200 --min-history 50

echo
echo "== Four scripted robot agents (punctual-agent) over DDS: the fleet learns one route together"
PUNCTUAL_BIN="$bin" bash "$here/deploy/demo-agents.sh"

tasks="${DEMO_TASKS:-1000}"
seed="${DEMO_SEED:-1}"
out="${DEMO_OUT:-$(mktemp -d /tmp/punctual-demo.XXXXXX)}"
mkdir -p "$out"
config="$here/deploy/demo-service.yaml"
database="punctual_demo_$$"

echo
echo "== The simulated warehouse over the full stack: $tasks tasks, seed $seed"
echo "   output folder: $out"

service_pid=""
monitor_pid=""
dashboard_pid=""
tail_pid=""
# Stops a background process: SIGTERM, then wait for it (at most 15 s, then SIGKILL).
stop() {
  local pid="$1"
  [[ -n "$pid" ]] || return 0
  kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null || true; return 0; }
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 150); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null || true
}
cleanup() {
  stop "$dashboard_pid"
  dashboard_pid=""
  stop "$monitor_pid"
  monitor_pid=""
  stop "$tail_pid"
  tail_pid=""
  stop "$service_pid"
  service_pid=""
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Waits until `file` contains `text`, at most `seconds`; fails early when `pid` dies.
wait_for_line() {
  local file="$1" text="$2" seconds="$3" pid="$4" what="$5"
  local deadline=$((SECONDS + seconds))
  until grep -q -- "$text" "$file" 2>/dev/null; do
    if ! kill -0 "$pid" 2>/dev/null; then
      echo "demo: $what exited before it was ready; its log ($file):" >&2
      tail -n 20 "$file" >&2 || true
      return 1
    fi
    if ((SECONDS >= deadline)); then
      echo "demo: $what not ready within $seconds s; its log ($file):" >&2
      tail -n 20 "$file" >&2 || true
      return 1
    fi
    sleep 0.1
  done
}

createdb "$database"

# The monitor first, so that its readers are matched before any prediction is published.
"$bin/punctual-monitor" --domain 42 --partition punctual-demo \
  --participant-profile punctual_participant_local \
  --qos-profiles "$here/deploy/qos/punctual_profiles.xml" --no-summaries \
  > "$out/monitor.log" 2>&1 &
monitor_pid=$!
# Shows the monitor's lines as they come; ends by itself when the monitor does.
tail -n +1 -F --pid="$monitor_pid" "$out/monitor.log" 2>/dev/null &
tail_pid=$!

# The web dashboard, with the warehouse's map (a ROS map_server PGM + YAML).
dashboard="${DEMO_DASHBOARD:-127.0.0.1:8090}"
if [[ "$dashboard" != "off" ]]; then
  "$bin/punctual-sim" warehouse --export-map "$out/maps" 2> "$out/export-map.log"
  "$bin/punctual-dashboard" --listen "$dashboard" --maps "$out/maps" --domain 42 \
    --partition punctual-demo --participant-profile punctual_participant_local \
    --qos-profiles "$here/deploy/qos/punctual_profiles.xml" > "$out/dashboard.log" 2>&1 &
  dashboard_pid=$!
  if wait_for_line "$out/dashboard.log" "serving http" 20 "$dashboard_pid" "punctual-dashboard"; then
    echo "   dashboard: $(grep -o 'http://[^ ]*' "$out/dashboard.log" | head -n 1) (open it in a browser)"
  else
    echo "   (the demo goes on without the dashboard)"
    dashboard_pid=""
  fi
fi

"$bin/punctual-service" --config "$config" --database "dbname=$database" \
  > "$out/service.log" 2>&1 &
service_pid=$!
wait_for_line "$out/service.log" "event=ready" 60 "$service_pid" "punctual-service"
echo "   punctual-service ready (pid $service_pid, log $out/service.log)"
echo "   its metrics: http://127.0.0.1:9464/metrics (health: /livez, /readyz)"

# The simulation finds the service itself (it waits for discovery and one answered request,
# at most --connect-timeout) and waits for every prediction and outcome it causes.
status=0
"$bin/punctual-sim" warehouse -n "$tasks" -s "$seed" --fleet-known \
  --service-config "$config" --deadline tat:-20:40:3:240 --action log \
  --service-timeout 20 --connect-timeout 60 --no-progress --pace "${DEMO_PACE:-0}" \
  -o "$out/warehouse.csv" --svg "$out/warehouse.svg" 2> "$out/sim.log" || status=$?

# Everything the simulation waited for has been published; stop the monitor, then the service.
if [[ -n "$dashboard_pid" && "${DEMO_HOLD_S:-0}" != "0" ]]; then
  echo "   the dashboard stays up ${DEMO_HOLD_S} s: $(grep -o 'http://[^ ]*' "$out/dashboard.log" | head -n 1)"
  sleep "${DEMO_HOLD_S}"
fi
stop "$dashboard_pid"
dashboard_pid=""
stop "$monitor_pid"
monitor_pid=""
wait "$tail_pid" 2>/dev/null || true
tail_pid=""
stop "$service_pid"
service_pid=""
echo
sed 's/^/   punctual-sim: /' "$out/sim.log"

if ((status != 0)); then
  echo "demo: punctual-sim failed (exit $status); see $out/sim.log and $out/service.log" >&2
  exit "$status"
fi
echo
echo "== Done. Per-task rows: $out/warehouse.csv, picture: $out/warehouse.svg"
grep -h "^predictions " "$out/sim.log" | sed 's/^/   simulation: /'
grep -h "^monitor: " "$out/monitor.log" | sed 's/^/   /' || true
rate="$(grep -ho 'correct rate [0-9.]*' "$out/sim.log" | awk '{print $3}')"
echo "   final correct prediction rate: ${rate:-n/a (nothing judged)}"
