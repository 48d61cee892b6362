#!/usr/bin/env bash
# Demo part: punctual-service, a terminal dashboard and four scripted robot agents over DDS.
# Needs PostgreSQL reachable through the PG* variables (deploy/demo.sh provides one) and the
# binaries in $PUNCTUAL_BIN. Every robot drives the same route, so they learn together: the
# first ten tasks of the fleet are LEARNING, the rest are predicted.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${PUNCTUAL_BIN:-$here/build/bin}"
domain="${PUNCTUAL_DEMO_DOMAIN:-$(( (RANDOM % 50) + 30 ))}"
robots="${PUNCTUAL_DEMO_ROBOTS:-4}"
tasks_per_robot="${PUNCTUAL_DEMO_TASKS:-15}"
total=$(( robots * tasks_per_robot ))
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

"$bin/punctual-service" --config "$here/deploy/service.yaml" --domain "$domain" \
  --min-history 10 --log-level warn &
service=$!
pids+=("$service")
"$bin/punctual-monitor" --log --domain "$domain" --until-outcomes "$total" --no-summaries &
monitor=$!
pids+=("$monitor")

agents=()
for r in $(seq 1 "$robots"); do
  # Paced a little, as a robot's stream would be, so the dashboard shows them arrive.
  "$here/deploy/scripted-tasks.sh" "$r" "$tasks_per_robot" |
    while IFS= read -r line; do printf '%s\n' "$line"; sleep 0.02; done |
    "$bin/punctual-agent" --robot-id "robot-$r" --domain "$domain" --wait-for-service 20 --linger 1 &
  agents+=("$!")
done
for a in "${agents[@]}"; do wait "$a"; done

# The monitor stops by itself after the last outcome; give it a bounded time to get there.
for _ in $(seq 1 300); do
  kill -0 "$monitor" 2>/dev/null || break
  sleep 0.1
done
kill -0 "$monitor" 2>/dev/null && { echo "demo: not every outcome arrived in 30 s" >&2; kill "$monitor"; }
wait "$monitor" || true
kill -TERM "$service"
wait "$service" || true
pids=()
