#!/usr/bin/env bash
# Builds the fuzz targets (PUNCTUAL_FUZZ=ON: clang, libFuzzer, AddressSanitizer,
# UndefinedBehaviorSanitizer) in their own build tree and runs each one for a bounded
# time, two at a time. Fails on a crash, a sanitizer report, a leak or a timeout, and
# prints the reproducer's path and how to replay it.
#
# Environment:
#   FUZZ_BUILD_DIR  build tree (default build-fuzz)
#   FUZZ_SECONDS    seconds per target (default 30)
#   FUZZ_PARALLEL   targets run at once (default 2)
#   FUZZ_TARGETS    space-separated subset (default: all five)
#   JOBS            build jobs (default nproc)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"

build_dir="${FUZZ_BUILD_DIR:-build-fuzz}"
seconds="${FUZZ_SECONDS:-30}"
parallel="${FUZZ_PARALLEL:-2}"
jobs="${JOBS:-$(nproc)}"
targets="${FUZZ_TARGETS:-agent_stream scenario service_config converters engine}"

if ! command -v clang++ >/dev/null; then
  echo "fuzz: clang++ is missing (apt-get install clang libclang-rt-14-dev)" >&2
  exit 1
fi
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi

start=$(date +%s)
cmake -S . -B "$build_dir" -DPUNCTUAL_FUZZ=ON -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" "${launcher[@]}" >/dev/null
cmake --build "$build_dir" -j "$jobs"
built=$(date +%s)
echo "fuzz: build took $((built - start)) s"

bin="$build_dir/fuzz"
out="$build_dir/fuzz-out"
rm -rf "$out"
mkdir -p "$out"

# Seeds: the committed corpus of each target plus the shipped examples it reads.
seed() {
  local target="$1" dir="$out/corpus/$1"
  mkdir -p "$dir"
  if [ -d "tests/fuzz/corpus/$target" ]; then cp tests/fuzz/corpus/"$target"/* "$dir"/ 2>/dev/null || true; fi
  case "$target" in
    agent_stream) cp robot_agent/examples/task.jsonl "$dir"/ ;;
    scenario) cp sim_fleet/scenarios/*.yaml sim_fleet/experiments/scenarios/*.yaml "$dir"/ ;;
    service_config) cp deploy/service.yaml "$dir"/service.yaml
                    cp deploy/demo-service.yaml "$dir"/demo-service.yaml ;;
    converters) "$bin/punctual-fuzz-seeds" "$dir" ;;
  esac
}

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

run_one() {
  local target="$1"
  local art="$out/artifacts/$target"
  mkdir -p "$art"
  seed "$target"
  local dict=()
  if [ -f "tests/fuzz/dict/$target.dict" ]; then dict=(-dict="tests/fuzz/dict/$target.dict"); fi
  # -timeout: one input taking longer is a hang; the outer timeout guards libFuzzer itself.
  if timeout $((seconds + 120)) "$bin/fuzz_$target" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$art/" "${dict[@]}" \
      "$out/corpus/$target" >"$out/$target.log" 2>&1; then
    echo "fuzz: $target ok ($(grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$target.log" | grep -o '[0-9]*$') runs)"
  else
    echo "fuzz: $target FAILED (log: $out/$target.log)"
    grep -E 'ERROR: |runtime error|SUMMARY|Test unit written|invariant broken|uncaught|terminate' "$out/$target.log" | head -20
    for f in "$art"/*; do
      [ -e "$f" ] || continue
      echo "fuzz: reproducer $f  (replay: $bin/fuzz_$target $f)"
    done
    return 1
  fi
}

failed=0
running=0
for t in $targets; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$parallel" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
done
while [ "$running" -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
echo "fuzz: build and runs took $(( $(date +%s) - start )) s"
exit "$failed"
