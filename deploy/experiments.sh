#!/usr/bin/env bash
# Regenerates the evaluation report in sim_fleet/experiments/report/ (report.md, the task
# rows as CSV, the PNG plots, and calibration.md: the drive noise fitted to the paper's
# Table III, by punctual-experiments --calibrate): installs what is missing, builds, starts a throwaway
# PostgreSQL (never the machine's own cluster) for the corridor's full-stack run, and runs
# punctual-experiments at full size. About 7 minutes on 2 idle cores (861 s of CPU).
#
# Arguments go to punctual-experiments (e.g. --quick --out /tmp/report, or --seed 2).
# Environment: BUILD_DIR (default build), JOBS (default nproc).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

deploy/install-deps.sh
build_dir="${BUILD_DIR:-build}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j "${JOBS:-$(nproc)}" --target punctual_experiments_app punctual_service

out=(--out sim_fleet/experiments/report)
for a in "$@"; do [ "$a" = "--out" ] && out=(); done
# The calibration first (about 40 s): the report links its calibration.md.
"$build_dir/bin/punctual-experiments" --calibrate "${out[@]}" "$@"
# pg_virtualenv: a private cluster on a free port (fresh, so its database is empty), dropped
# when the command ends. Loopback DDS on a domain of its own.
PGPORT="$(deploy/free-pg-port.sh)" pg_virtualenv -t -v 15 -- \
  "$build_dir/bin/punctual-experiments" "${out[@]}" --full-stack --domain "${PUNCTUAL_EXPERIMENTS_DOMAIN:-77}" "$@"
