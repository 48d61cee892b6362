#!/usr/bin/env bash
# Installs what is missing, builds, starts a throwaway PostgreSQL and runs every test.
# Exits non-zero on any failure. Never touches the machine's own PostgreSQL cluster:
# pg_virtualenv creates a private cluster on a free port and drops it afterwards.
# Note: pg_virtualenv runs its cluster with fsync=off, which is fine for tests (durability
# across a machine crash is not what they check; a service kill -9 is, and that survives
# without fsync because the server itself keeps running).
#
# Environment: BUILD_DIR (default build), JOBS (default nproc), CTEST_ARGS (extra ctest flags),
# PUNCTUAL_FUZZ (default 1: then the fuzz targets run for a bounded time, tests/fuzz/run.sh;
# 0 skips them), PUNCTUAL_SANITIZE (default 0; 1: the suites are built once more with
# AddressSanitizer and UndefinedBehaviorSanitizer in build-asan and run again).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

deploy/install-deps.sh

build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"
werror=OFF
if [ "${CI:-}" = "true" ] || [ "${PUNCTUAL_WERROR:-}" = "ON" ]; then werror=ON; fi

# The container images that do not depend on this build (the Debian base, PostgreSQL), made
# while it compiles; tests/containers adds the executables (a failure here shows there).
deploy/containers/build-images.sh --prepare > /tmp/punctual-images-prepare.log 2>&1 &

cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DPUNCTUAL_WERROR="$werror"
cmake --build "$build_dir" -j "$jobs"

# Tests that need PostgreSQL fail (not skip) when it is missing; so do the tests that need
# network namespaces (root, ip, iptables) when run as root.
export PUNCTUAL_REQUIRE_PG=1
if [ "$(id -u)" -eq 0 ]; then export PUNCTUAL_REQUIRE_NETNS=1; fi
# Keep DDS traffic of the tests on this machine and off any other test run's domain.
export PUNCTUAL_TEST_DOMAIN="${PUNCTUAL_TEST_DOMAIN:-$(( (RANDOM % 100) + 100 ))}"

# shellcheck disable=SC2086
PGPORT="$(deploy/free-pg-port.sh)" pg_virtualenv -t -v 15 -- ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" ${CTEST_ARGS:-}

# The parsers of untrusted input under libFuzzer, a bounded time each (tests/fuzz/README.md).
if [ "${PUNCTUAL_FUZZ:-1}" != "0" ]; then
  JOBS="$jobs" FUZZ_SECONDS="${FUZZ_SECONDS:-20}" tests/fuzz/run.sh
fi

# Every suite again under AddressSanitizer and UndefinedBehaviorSanitizer (gcc).
if [ "${PUNCTUAL_SANITIZE:-0}" = "1" ]; then
  asan_dir="${ASAN_BUILD_DIR:-build-asan}"
  cmake -S . -B "$asan_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPUNCTUAL_SANITIZE=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1"
  cmake --build "$asan_dir" -j "$jobs"
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
  # shellcheck disable=SC2086
  PGPORT="$(deploy/free-pg-port.sh)" pg_virtualenv -t -v 15 -- ctest --test-dir "$asan_dir" --output-on-failure -j "$jobs" ${CTEST_ARGS:-}
fi
