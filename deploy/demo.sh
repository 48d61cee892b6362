#!/usr/bin/env bash
# The whole set-up on a fresh Debian 12 machine, then the main job:
# installs what is missing, builds, starts a throwaway PostgreSQL (never the machine's own
# cluster), loads a generated history and prints predictions with every formula term.
#
# Environment: BUILD_DIR (default build), JOBS (default nproc); deploy/demo-inner.sh's
# DEMO_* (e.g. DEMO_PACE=4 DEMO_HOLD_S=300 to watch the warehouse on the dashboard).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

deploy/install-deps.sh
build_dir="${BUILD_DIR:-build}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j "${JOBS:-$(nproc)}"

export PUNCTUAL_BIN="$here/$build_dir/bin"
export PUNCTUAL_HERE="$here"
# pg_virtualenv: a private cluster on a free port, dropped when the command ends.
PGPORT="$(deploy/free-pg-port.sh)" pg_virtualenv -t -v 15 -- bash "$here/deploy/demo-inner.sh"
