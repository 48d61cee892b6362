#!/bin/bash
# Entrypoint of the punctual-postgres image: on the first start makes the cluster in $PGDATA
# (superuser $POSTGRES_USER with the password $POSTGRES_PASSWORD, database $POSTGRES_DB;
# scram-sha-256 over the network, peer/trust only on the container's own socket), then runs
# PostgreSQL in the foreground, listening on every address of the container.
set -euo pipefail
bin=/usr/lib/postgresql/15/bin
fail() { echo "punctual-postgres: $*" >&2; exit 1; }
[ "$(id -u)" -ne 0 ] || fail "run as the postgres user, not root"
if [ ! -s "$PGDATA/PG_VERSION" ]; then
  [ -n "${POSTGRES_PASSWORD:-}" ] || fail "POSTGRES_PASSWORD must be set to make a new cluster"
  pwfile="$(mktemp)"
  printf '%s\n' "$POSTGRES_PASSWORD" > "$pwfile"
  "$bin/initdb" -D "$PGDATA" -U "$POSTGRES_USER" --pwfile="$pwfile" -E UTF8 --locale=C.UTF-8 \
    --auth-local=trust --auth-host=scram-sha-256 > /dev/null
  rm -f "$pwfile"
  {
    echo "host all all 0.0.0.0/0 scram-sha-256"
    echo "host all all ::/0 scram-sha-256"
  } >> "$PGDATA/pg_hba.conf"
  if [ "$POSTGRES_DB" != "postgres" ]; then
    echo "CREATE DATABASE \"$POSTGRES_DB\" OWNER \"$POSTGRES_USER\";" |
      "$bin/postgres" --single -D "$PGDATA" -j template1 > /dev/null
  fi
  echo "punctual-postgres: cluster made in $PGDATA (database $POSTGRES_DB, user $POSTGRES_USER)"
fi
exec "$bin/postgres" -D "$PGDATA" -c listen_addresses='*' -c unix_socket_directories=/run/postgresql "$@"
