#!/usr/bin/env bash
# Prints a TCP port on 127.0.0.1 that no server (and no PostgreSQL socket) is using, for a
# throwaway cluster. pg_virtualenv -t does not see other clusters' ports, so it is told one.
set -euo pipefail
start=$(( 55000 + (RANDOM % 2000) ))
for ((p = start; p < start + 500; p++)); do
  [ -e "/var/run/postgresql/.s.PGSQL.$p" ] && continue
  if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
    echo "$p"
    exit 0
  fi
done
echo "free-pg-port: no free port found from $start" >&2
exit 1
