#!/usr/bin/env bash
# The integration test in containers: PostgreSQL, punctual-service, a Fast DDS discovery
# server, two simulated fleets and a monitor, each in its own container with its own address
# on a podman network of this run, so DDS goes between network namespaces. Images are built
# once, from the build under test (deploy/containers/build-images.sh).
#   1. both fleets run; every task gets a prediction and an outcome, the rows in PostgreSQL
#      match the fleets' outputs, the monitor saw every prediction and outcome;
#   2. the same with the service's container killed (SIGKILL) and started again mid-run:
#      nothing lost, nothing twice;
#   3. the same with PostgreSQL's container stopped mid-run (the fleets end their tasks while
#      it is away) and started again;
#   4. a hot standby (--standby, a journal volume of its own) follows the service; the
#      service's container is killed mid-run and the standby takes over: nothing lost, nothing
#      twice (README "Scaling", deploy/containers/punctual-ha.yaml);
#   5. shards by environment (deploy/containers/punctual-shards.yaml): two services, each
#      owning one environment, on the same PostgreSQL, each fleet in its environment's
#      partitions, and a monitor of every environment ('*') that saw both fleets' tasks;
#   6. PostgreSQL failover: a streaming hot standby of PostgreSQL (the image's pg_basebackup
#      -R), replication made synchronous; a service on both servers (host=A,B
#      target_session_attrs=read-write); the primary's container killed mid-run, the standby
#      promoted by hand (pg_promote()); the service's journal drains into the promoted
#      server: every row of phases 1-6 there once;
#   7. two discovery servers (the service with --discovery naming both, the fleets and a
#      monitor with both in ROS_DISCOVERY_SERVER); the first server's container killed
#      mid-run: the running fleet goes on, a fleet started after the kill discovers the
#      service through the second server alone.
# Every container, volume and the network carry this run's prefix and are removed on exit,
# whatever the outcome. Fails (never skips) when podman or root is missing.
# Usage: containers_test.sh BUILD_DIR
# Environment: PUNCTUAL_TEST_DOMAIN (DDS domain inside the containers, default 63),
# CONTAINERS_TEST_TASKS (tasks per fleet and phase, default 40), KEEP (1: keep the folder
# with the outputs).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:?usage: containers_test.sh BUILD_DIR}" && pwd)"
fail() { echo "containers_test: FAIL: $*" >&2; exit 1; }
say() { echo "containers_test: [$((SECONDS - t0)) s] $*"; }
t0=$SECONDS

command -v podman >/dev/null ||
  fail "podman is not installed; deploy/install-deps.sh installs podman, runc, netavark, debootstrap"
[ "$(id -u)" -eq 0 ] || fail "needs root (debootstrap for the base image, rootful podman networks)"
command -v runc >/dev/null || fail "runc is not installed (deploy/install-deps.sh installs it)"
export CONTAINERS_CONF="$repo/deploy/containers/containers.conf"

domain="${PUNCTUAL_TEST_DOMAIN:-63}"
tasks="${CONTAINERS_TEST_TASKS:-40}"
run="pct-$(date +%H%M%S)-$$"
work="$(mktemp -d "/tmp/$run-XXXX")"
net="$run-net"
password="pw-$RANDOM$RANDOM"

cleanup() {
  local rc=$?
  for c in $(podman ps -a --filter "name=^$run-" --format '{{.Names}}' 2>/dev/null); do
    podman logs "$c" > "$work/${c#"$run-"}.podman.log" 2>&1 || true
    if [ "$rc" -ne 0 ]; then
      echo "--- podman logs $c (last 25 lines)" >&2
      tail -n 25 "$work/${c#"$run-"}.podman.log" >&2
    fi
  done
  podman ps -a --filter "name=^$run-" --format '{{.Names}}' 2>/dev/null |
    xargs -r podman rm -f -v -t 0 > /dev/null 2>&1 || true
  podman volume ls --filter "name=^$run-" --format '{{.Name}}' 2>/dev/null |
    xargs -r podman volume rm -f > /dev/null 2>&1 || true
  podman network rm -f "$net" > /dev/null 2>&1 || true
  if [ "${KEEP:-0}" = "1" ]; then echo "containers_test: outputs kept in $work"; else rm -rf "$work"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# What an earlier run killed outright (SIGKILL, e.g. a ctest timeout) could not remove: its
# containers, volumes and network carry the process id of a run that is gone.
for kind in container volume network; do
  case "$kind" in
    container) list=(podman ps -a --format '{{.Names}}') ;;
    volume) list=(podman volume ls --format '{{.Name}}') ;;
    network) list=(podman network ls --format '{{.Name}}') ;;
  esac
  for name in $("${list[@]}" 2>/dev/null | grep -E '^pct-[0-9]{6}-[0-9]+-' || true); do
    pid="$(echo "$name" | cut -d- -f3)"
    if ! kill -0 "$pid" 2>/dev/null; then
      case "$kind" in
        container) podman rm -f -v -t 0 "$name" > /dev/null 2>&1 || true ;;
        *) podman "$kind" rm -f "$name" > /dev/null 2>&1 || true ;;
      esac
    fi
  done
done

# podman without systemd logs that it cannot add health-check timers; the checks are run
# here with `podman healthcheck run`.
quiet() { grep -v 'unable to get systemd connection\|failed to connect to syslog' >&2 || true; }

say "building the images from $build"
PUNCTUAL_IMAGE_TAG=test "$repo/deploy/containers/build-images.sh" "$build" > "$work/images.log" 2>&1 ||
  { cat "$work/images.log" >&2; fail "building the images failed"; }
grep 'build-images:\|base-image:' "$work/images.log" | grep -v 'runtime packages' || true
# By id: another run retagging :test meanwhile changes nothing here.
image="$(podman image inspect --format '{{.Id}}' localhost/punctual:test)"
pg_image="$(podman image inspect --format '{{.Id}}' localhost/punctual-postgres:test)"
say "images built"

podman network create "$net" > /dev/null
# PostgreSQL at a fixed address of the network, named in the service's /etc/hosts: no lookup
# in podman's DNS, where a stopped container's name is gone and a dropped query once took
# 40 s here.
subnet="$(podman network inspect "$net" --format '{{range .Subnets}}{{.Subnet}}{{end}}')"
address_at() { /usr/bin/python3 -c 'import ipaddress, sys; print(list(ipaddress.ip_network(sys.argv[1]).hosts())[int(sys.argv[2])])' "$subnet" "$1"; }
pg_ip="$(address_at -5)"
# The discovery server too: the participants resolve ROS_DISCOVERY_SERVER once, at start.
ds_ip="$(address_at -6)"
# And the same MAC address after a restart: the service's cached neighbour entry stays right
# (with a new one, its reconnects went to the old address for about 20 s).
pg_mac="$(printf '02:50:47:%02x:%02x:%02x' $((RANDOM % 256)) $((RANDOM % 256)) $((RANDOM % 256)))"
ds="$ds_ip:11811"
# Phases 6 and 7: PostgreSQL's streaming standby and a second discovery server.
pg2_ip="$(address_at -7)"
ds1_ip="$(address_at -8)"
ds1="$ds1_ip:11811"
podman volume create "$run-pgdata" > /dev/null

wait_healthy() {  # NAME SECONDS
  local i
  for ((i = 0; i < $2 * 5; i++)); do
    if podman healthcheck run "$1" > /dev/null 2>&1; then return 0; fi
    [ "$(podman inspect --format '{{.State.Running}}' "$1" 2>/dev/null)" = "true" ] ||
      fail "container $1 stopped: $(podman logs --tail 20 "$1" 2>&1)"
    sleep 0.2
  done
  fail "container $1 not healthy within $2 s"
}
wait_log() {  # NAME TEXT SECONDS [COUNT]
  local i
  for ((i = 0; i < $3 * 5; i++)); do
    [ "$(podman logs "$1" 2>&1 | grep -c -- "$2")" -ge "${4:-1}" ] && return 0
    sleep 0.2
  done
  fail "no '$2' (x${4:-1}) in the log of $1 within $3 s"
}

podman run -d --name "$run-postgres" --network "$net" --ip "$pg_ip" --mac-address "$pg_mac" -v "$run-pgdata:/var/lib/postgresql/data" \
  -e POSTGRES_PASSWORD="$password" "$pg_image" -c fsync=on > /dev/null 2> >(quiet)
podman run -d --name "$run-discovery" --network "$net" --ip "$ds_ip" "$image" \
  fast-discovery-server -i 0 -p 11811 > /dev/null 2> >(quiet)
wait_healthy "$run-postgres" 60
wait_healthy "$run-discovery" 30
say "PostgreSQL and the discovery server are up"

# The project's service configuration and QoS profiles, mounted read-only.
dds_flags=(--domain "$domain" --participant-profile punctual_participant_container)
# How the services and fleets find PostgreSQL and the discovery server (phases 6 and 7 change
# them), and the PostgreSQL container the checks read.
database="host=$run-postgres dbname=punctual user=punctual"
pg_hosts=(--add-host "$run-postgres:$pg_ip")
discovery_env=(-e "ROS_DISCOVERY_SERVER=$ds")
pg_container="$run-postgres"
# start_service NAME [FLAG...]: punctual-service in container $run-NAME, its journal on the
# volume $run-NAME-journal.
start_service() {
  local name="$1"
  shift
  podman volume exists "$run-$name-journal" || podman volume create "$run-$name-journal" > /dev/null
  podman run -d --name "$run-$name" --network "$net" "${pg_hosts[@]}" "${discovery_env[@]}" \
    -e PGPASSWORD="$password" -v "$repo/deploy/service.yaml:/etc/punctual/service.yaml:ro" \
    -v "$repo/deploy/qos:/etc/punctual/qos:ro" -v "$run-$name-journal:/var/lib/punctual/journal" "$image" \
    punctual-service --config /etc/punctual/service.yaml --qos-profiles /etc/punctual/qos/punctual_profiles.xml \
    --journal-dir /var/lib/punctual/journal --database "$database" \
    --database-start-wait 60 "${dds_flags[@]}" "$@" > /dev/null 2> >(quiet)
}
start_service service
wait_healthy "$run-service" 60
wait_log "$run-service" "event=ready" 30
say "punctual-service is ready"

podman run -d --name "$run-monitor" --network "$net" -e ROS_DISCOVERY_SERVER="$ds" "$image" \
  punctual-monitor --no-summaries "${dds_flags[@]}" > /dev/null 2> >(quiet)
wait_healthy "$run-monitor" 30

# Fleet B is the same room with a robot of its own name (robot ids are DDS instance keys).
sed 's/pioneer-1/pioneer-2/' "$repo/sim_fleet/scenarios/paper_c1.yaml" > "$work/paper_c1_b.yaml"
chmod 0644 "$work/paper_c1_b.yaml"

# start_fleet NAME PHASE SCENARIO [MOUNT]: a fleet in its own container (with the simulator's
# flags sim_flags); CSV rows to $work/NAME-PHASE.csv (stdout), its log to .log.
sim_flags=()
start_fleet() {
  local name="$1" phase="$2" scenario="$3"
  shift 3
  podman run --rm --name "$run-$name-$phase" --network "$net" "${discovery_env[@]}" "$@" \
    "$image" punctual-sim "$scenario" -n "$n" -s "$((phase * 10 + ${#name}))" -f csv --no-progress \
    --run-id "$phase$name" --service-timeout 90 --connect-timeout 60 "${dds_flags[@]}" \
    "${sim_flags[@]}" > "$work/$name-$phase.csv" 2> "$work/$name-$phase.log" &
  pids+=($!)
}
rows() { local n=0; [ -f "$1" ] && n=$(wc -l < "$1"); echo $((n > 0 ? n - 1 : 0)); }
wait_rows() {  # FILE ROWS SECONDS
  local i
  for ((i = 0; i < $3 * 20; i++)); do
    [ "$(rows "$1")" -ge "$2" ] && return 0
    sleep 0.05
  done
  fail "$1: fewer than $2 rows within $3 s"
}
finish_fleets() {  # PHASE
  local p rc=0
  for p in "${pids[@]}"; do wait "$p" || rc=1; done
  pids=()
  if [ "$rc" -ne 0 ]; then
    tail -n 5 "$work"/*-"$1".log >&2
    fail "phase $1: a fleet failed (a task without prediction or outcome stops the run)"
  fi
}
# check PHASE...: PostgreSQL's rows against every fleet output of these phases, and the monitor.
# The monitors' lines: the unsharded one's, and the one of every environment once it runs.
monitor_logs() {
  { podman logs "$run-monitor" 2>&1
    podman container exists "$run-monitor-all" && podman logs "$run-monitor-all" 2>&1
    podman container exists "$run-monitor-ds" && podman logs "$run-monitor-ds" 2>&1; } > "$work/monitor.log" || true
}
check() {
  local i
  monitor_logs
  for ((i = 0; i < 150; i++)); do
    podman exec "$pg_container" psql -U punctual -d punctual -AtX -F $'\t' -c \
      "SELECT t.task_id, t.robot_id, t.state, t.end_reason, t.deadline_s, t.partial_time_s,
              t.total_time_s, t.prediction_mode, t.prediction->>'verdict', t.prediction->>'slack_s',
              t.prediction->>'history_count', t.prediction_correct,
              (SELECT count(*) FROM history h WHERE h.task_id = t.task_id)
         FROM tasks t ORDER BY t.task_id" > "$work/tasks.tsv"
    monitor_logs
    if /usr/bin/python3 "$repo/tests/containers/compare.py" --quiet "$work" "$@" 2>/dev/null; then break; fi
    sleep 0.2  # the service's writer may still be draining its queue into PostgreSQL
  done
  /usr/bin/python3 "$repo/tests/containers/compare.py" "$work" "$@" || fail "phase $*: see above"
}

pids=()
n="$tasks"
say "phase 1: two fleets of $n tasks each"
start_fleet a 1 paper_c1
start_fleet b 1 /scenarios/paper_c1_b.yaml -v "$work/paper_c1_b.yaml:/scenarios/paper_c1_b.yaml:ro"
finish_fleets 1
check 1
say "phase 1 passed"

say "phase 2: the service's container killed mid-run and started again"
start_fleet a 2 paper_c1
start_fleet b 2 /scenarios/paper_c1_b.yaml -v "$work/paper_c1_b.yaml:/scenarios/paper_c1_b.yaml:ro"
wait_rows "$work/a-2.csv" 5 60
podman kill -s KILL "$run-service" > /dev/null
at_kill="$(rows "$work/a-2.csv") $(rows "$work/b-2.csv")"
[ "$(rows "$work/a-2.csv")" -lt "$tasks" ] || fail "phase 2: fleet a had ended before the kill"
podman wait "$run-service" > /dev/null 2>&1 || true
say "service killed with fleets at $at_kill of $tasks tasks; starting it again"
podman start "$run-service" > /dev/null 2> >(quiet)
wait_log "$run-service" "event=ready" 60 2
say "service ready again: $(podman logs "$run-service" 2>&1 | grep 'event=resumed' | tail -1 | sed 's/.*event=resumed //')"
finish_fleets 2
check 1 2
say "phase 2 passed"

# Three times as many tasks: stopping a container takes a few seconds, the fleets must still run.
n=$((3 * tasks))
say "phase 3: PostgreSQL's container stopped mid-run, then started again ($n tasks per fleet)"
start_fleet a 3 paper_c1
start_fleet b 3 /scenarios/paper_c1_b.yaml -v "$work/paper_c1_b.yaml:/scenarios/paper_c1_b.yaml:ro"
wait_rows "$work/a-3.csv" 5 60
podman stop -t 10 "$run-postgres" > /dev/null 2> >(quiet)
at_stop="$(rows "$work/a-3.csv") $(rows "$work/b-3.csv")"
[ "$(rows "$work/a-3.csv")" -lt "$n" ] || fail "phase 3: fleet a had ended before PostgreSQL stopped"
say "PostgreSQL stopped with fleets at $at_stop of $n tasks; they go on without it"
finish_fleets 3
podman start "$run-postgres" > /dev/null 2> >(quiet)
wait_healthy "$run-postgres" 60
say "PostgreSQL started again"
check 1 2 3
away="$(podman logs "$run-service" 2>&1 | grep -c 'event=store_unavailable' || true)"
[ "$away" -ge 1 ] || fail "phase 3: the service never found PostgreSQL away (the outage came too late)"
say "the service's writer found PostgreSQL away $away time(s) and caught up"
say "phase 3 passed"

n="$tasks"
say "phase 4: a hot standby takes over from the service's container killed mid-run"
start_service standby --standby
wait_healthy "$run-standby" 60
wait_log "$run-standby" "event=following_leader" 30
start_fleet a 4 paper_c1
start_fleet b 4 /scenarios/paper_c1_b.yaml -v "$work/paper_c1_b.yaml:/scenarios/paper_c1_b.yaml:ro"
wait_rows "$work/a-4.csv" 5 60
podman kill -s KILL "$run-service" > /dev/null
killed_at="$(date +%s%N)"
at_kill="$(rows "$work/a-4.csv") $(rows "$work/b-4.csv")"
[ "$(rows "$work/a-4.csv")" -lt "$tasks" ] || fail "phase 4: fleet a had ended before the kill"
wait_log "$run-standby" "event=takeover" 30
say "service killed with fleets at $at_kill of $tasks tasks; the standby took over within" \
  "$(( ($(date +%s%N) - killed_at) / 1000000 )) ms: $(podman logs "$run-standby" 2>&1 | grep 'event=takeover' | sed 's/.*event=takeover //')"
finish_fleets 4
check 1 2 3 4
say "phase 4 passed"

# For phase 6, made while phase 5 runs: PostgreSQL's standby, which on its first start copies
# the primary (the image's pg_basebackup -R) and streams from it (punctual-ha.yaml's
# punctual-postgres-2); for phase 7 a second discovery server (-i 1: the second in the lists).
podman volume create "$run-pgdata-2" > /dev/null
podman run -d --name "$run-postgres-2" --network "$net" --ip "$pg2_ip" -v "$run-pgdata-2:/var/lib/postgresql/data" \
  -e POSTGRES_PASSWORD="$password" -e POSTGRES_PRIMARY_HOST="$pg_ip" "$pg_image" -c fsync=on > /dev/null 2> >(quiet)
podman run -d --name "$run-discovery-1" --network "$net" --ip "$ds1_ip" "$image" \
  fast-discovery-server -i 1 -p 11811 > /dev/null 2> >(quiet)

say "phase 5: shards by environment, paper-room-c1 and warehouse-b, one PostgreSQL"
podman stop -t 10 "$run-standby" > /dev/null 2> >(quiet)
start_service shard-c1 --environments paper-room-c1
start_service shard-wb --environments warehouse-b
podman run -d --name "$run-monitor-all" --network "$net" -e ROS_DISCOVERY_SERVER="$ds" "$image" \
  punctual-monitor --no-summaries --environments '*' "${dds_flags[@]}" > /dev/null 2> >(quiet)
wait_log "$run-shard-c1" "event=ready" 60
wait_log "$run-shard-wb" "event=ready" 60
wait_healthy "$run-monitor-all" 30
say "the shards and a monitor of every environment are up"
sed 's/pioneer-1/pioneer-2/; s/^environment: paper-room-c1/environment: warehouse-b/' \
  "$repo/sim_fleet/scenarios/paper_c1.yaml" > "$work/paper_wb.yaml"
chmod 0644 "$work/paper_wb.yaml"
grep -q '^environment: warehouse-b' "$work/paper_wb.yaml" || fail "phase 5: no environment line to change"
n=$((tasks / 2))
sim_flags=(--environment paper-room-c1)
start_fleet a 5 paper_c1
sim_flags=(--environment warehouse-b)
start_fleet b 5 /scenarios/paper_wb.yaml -v "$work/paper_wb.yaml:/scenarios/paper_wb.yaml:ro"
sim_flags=()
finish_fleets 5
check 1 2 3 4 5
by_env="$(podman exec "$run-postgres" psql -U punctual -d punctual -AtX -F ' ' -c \
  "SELECT environment_id, count(*) FROM tasks WHERE task_id LIKE '5%' GROUP BY 1 ORDER BY 1" | tr '\n' ' ')"
[ "$by_env" = "paper-room-c1 $n warehouse-b $n " ] || fail "phase 5: tasks by environment: $by_env"
# Partition matching, not filtering: no shard refused another environment's event, and the
# unsharded monitor saw none of these tasks (the monitor of every environment saw them all).
for c in shard-c1 shard-wb; do
  ! podman logs "$run-$c" 2>&1 | grep -q 'event=rejected' ||
    fail "phase 5: $c refused events: $(podman logs "$run-$c" 2>&1 | grep -m 3 'event=rejected')"
done
seen="$(podman logs "$run-monitor" 2>&1 | awk '($1 == "predict" || $1 == "outcome") && $3 ~ /^5/' | wc -l)"
[ "$seen" -eq 0 ] || fail "phase 5: the unsharded monitor saw $seen lines of the shards' tasks"
say "phase 5 passed: tasks by environment: $by_env"

# sql CONTAINER QUERY: one value from PostgreSQL in that container.
sql() { podman exec "$1" psql -U punctual -d punctual -AtX -c "$2" 2>&1; }
wait_sql() {  # CONTAINER QUERY VALUE SECONDS
  local i
  for ((i = 0; i < $4 * 5; i++)); do
    [ "$(sql "$1" "$2")" = "$3" ] && return 0
    sleep 0.2
  done
  fail "$1: '$2' is '$(sql "$1" "$2")', not '$3', after $4 s"
}
ms_since() { echo $(( ($(date +%s%N) - $1) / 1000000 )); }

phase_t0=$SECONDS
say "phase 6: PostgreSQL's primary killed mid-run, its streaming standby promoted"
# The shards of phase 5 stopped (they know only the first discovery server).
podman stop -t 10 "$run-shard-c1" "$run-shard-wb" > /dev/null 2> >(quiet)
# The service lists both servers, libpq picks the writable one (connect_timeout: a dead
# server's address costs 2 s an attempt, not 5). Its discovery: the project's --discovery with
# both servers; the fleets and a new monitor: ROS_DISCOVERY_SERVER with both.
database="host=$run-postgres,$run-postgres-2 dbname=punctual user=punctual target_session_attrs=read-write connect_timeout=2"
pg_hosts=(--add-host "$run-postgres:$pg_ip" --add-host "$run-postgres-2:$pg2_ip")
discovery_env=()
start_service service-ha --discovery "udp://$ds,udp://$ds1"
discovery_env=(-e "ROS_DISCOVERY_SERVER=$ds;$ds1")
podman run -d --name "$run-monitor-ds" --network "$net" "${discovery_env[@]}" "$image" \
  punctual-monitor --no-summaries "${dds_flags[@]}" > /dev/null 2> >(quiet)
wait_healthy "$run-postgres-2" 60
wait_sql "$run-postgres" "SELECT count(*) FROM pg_stat_replication WHERE state = 'streaming'" 1 30
# Synchronous from now on, as punctual-ha.yaml's primary (not before the copy: the standby's
# copy of the settings must not wait for a standby of its own once promoted): a commit the
# primary acknowledged is on the standby, so its death loses none.
sql "$run-postgres" "ALTER SYSTEM SET synchronous_standby_names = '*'" > /dev/null
sql "$run-postgres" "SELECT pg_reload_conf()" > /dev/null
wait_sql "$run-postgres" "SELECT count(*) FROM pg_stat_replication WHERE sync_state = 'sync'" 1 30
[ "$(sql "$run-postgres-2" "SELECT pg_is_in_recovery()")" = "t" ] || fail "phase 6: postgres-2 is not a standby"
wait_healthy "$run-discovery-1" 30
say "streaming standby of PostgreSQL in sync, second discovery server up"
wait_log "$run-service-ha" "event=ready" 60
wait_healthy "$run-service-ha" 30
wait_healthy "$run-monitor-ds" 30
say "punctual-service on both PostgreSQL servers and both discovery servers is ready"
# Fleet a paced as in phase 7 (about 8 s): still running when the primary dies, however long
# the kill takes on a busy host, and after the promotion (its later writes go to the new
# primary directly).
n="$tasks"
sim_flags=(--pace 500)
start_fleet a 6 paper_c1
sim_flags=()
start_fleet b 6 /scenarios/paper_c1_b.yaml -v "$work/paper_c1_b.yaml:/scenarios/paper_c1_b.yaml:ro"
wait_rows "$work/a-6.csv" 5 60
podman kill -s KILL "$run-postgres" > /dev/null
killed_at="$(date +%s%N)"
at_kill="$(rows "$work/a-6.csv") $(rows "$work/b-6.csv")"
[ "$(rows "$work/a-6.csv")" -lt "$n" ] || fail "phase 6: fleet a had ended before the primary died"
podman wait "$run-postgres" > /dev/null 2>&1 || true
wait_log "$run-service-ha" "event=store_unavailable" 30
say "primary killed with fleets at $at_kill of $n tasks; the service's writes wait in its journal" \
  "($(ms_since "$killed_at") ms to its first failed write); promoting the standby"
[ "$(sql "$run-postgres-2" "SELECT pg_promote()")" = "t" ] || fail "phase 6: pg_promote() failed"
promoted_at="$(date +%s%N)"
wait_log "$run-service-ha" "event=store_available" 30
drained_ms="$(ms_since "$promoted_at")"
wait_log "$run-service-ha" "event=leadership_held" 30
# What the journal held when the promoted server took writes (replayed to it).
# The whole log first: grep -m 1 on podman's pipe would end podman with SIGPIPE, which
# pipefail turns into an exit of this script.
service_log="$(podman logs "$run-service-ha" 2>&1)"
replayed="$(grep 'event=store_available' <<< "$service_log" | sed -n '1s/.*pending=\([0-9]*\).*/\1/p')"
[ "${replayed:-0}" -ge 1 ] || fail "phase 6: the service had nothing in its journal to replay"
say "promoted; the service wrote to it again within $drained_ms ms, replaying $replayed journal" \
  "entries, and took its leadership there"
finish_fleets 6
pg_container="$run-postgres-2"
check 1 2 3 4 5 6
[ "$(sql "$pg_container" "SELECT pg_is_in_recovery()")" = "f" ] || fail "phase 6: postgres-2 not promoted"
[ "$(podman inspect --format '{{.State.Running}}' "$run-postgres")" = "false" ] ||
  fail "phase 6: the old primary runs again"
say "phase 6 passed in $((SECONDS - phase_t0)) s: every row of phases 1-6 on the promoted standby, once"

phase_t0=$SECONDS
say "phase 7: discovery through two servers, the first killed mid-run"
# Fleet a, paced (500 simulated seconds a second: a task of about 105 s in 0.2 s), runs for
# about 8 s: long enough to outlive the participants' 4 s lease after the kill (the matches
# stand without the server); fleet b starts after the kill: only the second server is there
# to introduce it to the service and the monitor.
n="$tasks"
sim_flags=(--pace 500)
start_fleet a 7 paper_c1
sim_flags=()
wait_rows "$work/a-7.csv" 5 60
podman kill -s KILL "$run-discovery" > /dev/null
killed_at="$(date +%s%N)"
at_kill="$(rows "$work/a-7.csv")"
[ "$at_kill" -lt "$n" ] || fail "phase 7: fleet a had ended before the server died"
podman wait "$run-discovery" > /dev/null 2>&1 || true
start_fleet b 7 /scenarios/paper_c1_b.yaml -v "$work/paper_c1_b.yaml:/scenarios/paper_c1_b.yaml:ro"
say "discovery server 0 killed with fleet a at $at_kill of $n tasks; fleet b started after it"
wait "${pids[0]}" || { tail -n 5 "$work/a-7.log" >&2; fail "phase 7: fleet a failed after the kill"; }
pids=("${pids[@]:1}")
a_after_ms="$(ms_since "$killed_at")"
[ "$a_after_ms" -gt 4500 ] || fail "phase 7: fleet a ended $a_after_ms ms after the kill, within the 4 s lease"
finish_fleets 7
check 1 2 3 4 5 6 7
# The monitor on both servers alone (not the union of every monitor) saw every task.
podman logs "$run-monitor-ds" > "$work/monitor-ds.log" 2>&1
for what in predict outcome; do
  seen="$(awk -v w="$what" '$1 == w && $3 ~ /^7/ { print $3 }' "$work/monitor-ds.log" | sort -u | wc -l)"
  [ "$seen" -eq $((2 * n)) ] || fail "phase 7: the monitor on both servers printed $seen ${what}s, not $((2 * n))"
done
say "phase 7 passed in $((SECONDS - phase_t0)) s: fleet a went on $a_after_ms ms after the kill," \
  "fleet b found the service through server 1 alone"
say "ok: $((SECONDS - t0)) s in total"
