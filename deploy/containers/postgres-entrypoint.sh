#!/bin/bash
# Entrypoint of the punctual-postgres image: on the first start makes the cluster in $PGDATA
# (superuser $POSTGRES_USER with the password $POSTGRES_PASSWORD, database $POSTGRES_DB;
# scram-sha-256 over the network, peer/trust only on the container's own socket), then runs
# PostgreSQL in the foreground, listening on every address of the container.
# With POSTGRES_PRIMARY_HOST set, the first start instead copies that primary with
# `pg_basebackup -R` (as $POSTGRES_USER, password $POSTGRES_PASSWORD; retried until it
# answers) and runs as its streaming hot standby; promote it with
# `pg_ctl promote -D $PGDATA` (README "Scaling").
set -euo pipefail
bin=/usr/lib/postgresql/15/bin
fail() { echo "punctual-postgres: $*" >&2; exit 1; }
[ "$(id -u)" -ne 0 ] || fail "run as the postgres user, not root"
if [ ! -s "$PGDATA/PG_VERSION" ] && [ -n "${POSTGRES_PRIMARY_HOST:-}" ]; then
  [ -n "${POSTGRES_PASSWORD:-}" ] || fail "POSTGRES_PASSWORD must be set to copy the primary"
  for ((i = 0; ; i++)); do
    if PGPASSWORD="$POSTGRES_PASSWORD" "$bin/pg_basebackup" -h "$POSTGRES_PRIMARY_HOST" \
         -U "$POSTGRES_USER" -D "$PGDATA" -R -X stream -c fast -w 2> /tmp/basebackup.err; then
      break
    fi
    [ "$i" -lt 120 ] || { cat /tmp/basebackup.err >&2; fail "cannot copy $POSTGRES_PRIMARY_HOST"; }
    rm -rf "${PGDATA:?}"/* && sleep 1
  done
  chmod 0700 "$PGDATA"
  echo "punctual-postgres: hot standby of $POSTGRES_PRIMARY_HOST made in $PGDATA"
elif [ ! -s "$PGDATA/PG_VERSION" ]; then
  [ -n "${POSTGRES_PASSWORD:-}" ] || fail "POSTGRES_PASSWORD must be set to make a new cluster"
  pwfile="$(mktemp)"
  printf '%s\n' "$POSTGRES_PASSWORD" > "$pwfile"
  "$bin/initdb" -D "$PGDATA" -U "$POSTGRES_USER" --pwfile="$pwfile" -E UTF8 --locale=C.UTF-8 \
    --auth-local=trust --auth-host=scram-sha-256 > /dev/null
  rm -f "$pwfile"
  {
    echo "host all all 0.0.0.0/0 scram-sha-256"
    echo "host all all ::/0 scram-sha-256"
    echo "host replication all 0.0.0.0/0 scram-sha-256"
    echo "host replication all ::/0 scram-sha-256"
  } >> "$PGDATA/pg_hba.conf"
  if [ "$POSTGRES_DB" != "postgres" ]; then
    echo "CREATE DATABASE \"$POSTGRES_DB\" OWNER \"$POSTGRES_USER\";" |
      "$bin/postgres" --single -D "$PGDATA" -j template1 > /dev/null
  fi
  echo "punctual-postgres: cluster made in $PGDATA (database $POSTGRES_DB, user $POSTGRES_USER)"
fi
exec "$bin/postgres" -D "$PGDATA" -c listen_addresses='*' -c unix_socket_directories=/run/postgresql "$@"
