#!/usr/bin/env bash
# Regenerates the dashboard's screenshot (service/dashboard/screenshot.png, shown in the
# README): punctual-service over a throwaway PostgreSQL, punctual-dashboard with the
# warehouse's exported map, the 20-robot warehouse run fast to build a history, then run
# again at 8x real time while headless Chromium loads the page and takes the picture.
# About 2 minutes. Needs a build (build/bin) and deploy/install-deps.sh's packages.
#
# Usage: deploy/dashboard-screenshot.sh [OUT.png]
# Environment: PUNCTUAL_BIN (binaries, default build/bin), SHOT_DOMAIN (DDS domain, default
# a random one in 150..199), SHOT_WARMUP_TASKS (default 1500).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${PUNCTUAL_BIN:-$here/build/bin}"
out="$(realpath -m "${1:-$here/service/dashboard/screenshot.png}")"
if [ -z "${PGHOST:-}" ]; then
  # A private PostgreSQL for this run, dropped at the end.
  PGPORT="$("$here/deploy/free-pg-port.sh")" exec pg_virtualenv -t -v 15 -- "$0" "$out"
fi
domain="${SHOT_DOMAIN:-$(( (RANDOM % 50) + 150 ))}"
partition="punctual-shot-$$"
config="$here/deploy/demo-service.yaml"
work="$(mktemp -d /tmp/punctual-shot.XXXXXX)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
dds=(--domain "$domain" --partition "$partition")

"$bin/punctual-sim" warehouse --export-map "$work/maps"
createdb "punctual_shot_$$"
"$bin/punctual-service" --config "$config" --database "dbname=punctual_shot_$$" "${dds[@]}" \
  > "$work/service.log" 2>&1 &
pids+=($!)
"$bin/punctual-dashboard" --listen 127.0.0.1:0 --maps "$work/maps" "${dds[@]}" \
  --participant-profile punctual_participant_local > "$work/dashboard.log" 2>&1 &
pids+=($!)
for _ in $(seq 300); do
  grep -q "event=ready" "$work/service.log" && grep -q "serving http" "$work/dashboard.log" && break
  sleep 0.2
done
url="$(grep -o 'http://[^ ]*' "$work/dashboard.log" | head -n 1)"
[ -n "$url" ] || { cat "$work/dashboard.log" >&2; exit 1; }
echo "dashboard-screenshot: dashboard at $url, logs in $work"

sim=(warehouse --fleet-known --service-config "$config" "${dds[@]}" --deadline tat:-20:40:3:240
     --action log --no-progress --connect-timeout 60 --service-timeout 20)
echo "dashboard-screenshot: building a history (${SHOT_WARMUP_TASKS:-1500} tasks, as fast as it runs)"
"$bin/punctual-sim" "${sim[@]}" -n "${SHOT_WARMUP_TASKS:-1500}" -s 1 -o "$work/warmup.csv" 2> "$work/warmup.log"
grep "^predictions" "$work/warmup.log" || true
echo "dashboard-screenshot: the fleet at 8x real time, then the picture"
"$bin/punctual-sim" "${sim[@]}" -n 200 -s 2 --pace 8 -o "$work/live.csv" 2> "$work/live.log" &
pids+=($!)
/usr/bin/python3 "$here/deploy/dashboard_screenshot.py" "$url" "$out" --robots 20 --judged 1 \
  --timeout 90 --settle 20 --miss
