#!/usr/bin/env bash
# The demo's main job, run by deploy/demo.sh inside a throwaway PostgreSQL (PG* variables
# are set by pg_virtualenv). Not meant to be run on its own.
set -euo pipefail
bin="${PUNCTUAL_BIN:?run deploy/demo.sh}"

echo "== Histories in PostgreSQL: generated runs of three routes, predictions with every term"
"$bin/punctual-history" demo --records 200 --min-history 50
