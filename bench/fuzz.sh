#!/usr/bin/env bash
# The long local fuzzing run (docs/FUZZING.md): FUZZ_TOTAL_SECONDS (default an hour) shared
# equally by the targets, one after the other, each in libFuzzer's fork mode with FUZZ_JOBS
# workers that go on past a crash (-ignore_crashes, -ignore_ooms, -ignore_timeouts), so that one
# known bug does not end the hour. Every finding is written to $FUZZ_FINDINGS/<target>/
# (crash-*, oom-*, timeout-*, leak-*); the inputs that grew coverage are kept in
# $FUZZ_WORK/<target>/ and are the start of the next run. A finding worth keeping goes to
# fuzz/findings/<target>/ (small files), where .ci/fuzz.sh runs it as a regression input.
#
#   FUZZ_TOTAL_SECONDS=3600  FUZZ_JOBS=2  FUZZ_TARGETS="brick nifti"  FUZZ_BUILD=build-fuzz
#   FUZZ_FINDINGS=$FUZZ_BUILD/findings-<date>   FUZZ_WORK=$FUZZ_BUILD/corpus-work (both ignored by git)
set -euo pipefail
cd "$(dirname "$0")/.."

FUZZ_TOTAL_SECONDS=${FUZZ_TOTAL_SECONDS:-3600}
FUZZ_JOBS=${FUZZ_JOBS:-2}
FUZZ_BUILD=${FUZZ_BUILD:-build-fuzz}
FUZZ_FINDINGS=${FUZZ_FINDINGS:-$FUZZ_BUILD/findings-$(date +%Y%m%d-%H%M%S)}
FUZZ_WORK=${FUZZ_WORK:-$FUZZ_BUILD/corpus-work}
all_targets=$(sed -n 's/^voxwall_fuzz_target(\([a-z0-9_]*\) .*/\1/p' fuzz/CMakeLists.txt | tr '\n' ' ')
FUZZ_TARGETS=${FUZZ_TARGETS:-$all_targets}
# shellcheck disable=SC2086
set -- $FUZZ_TARGETS
per=$((FUZZ_TOTAL_SECONDS / $#))

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$FUZZ_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVOXWALL_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" >/dev/null
cmake --build "$FUZZ_BUILD" --target fuzz_all -- -j"${FUZZ_JOBS}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export VOXWALL_FUZZ_SCRATCH
VOXWALL_FUZZ_SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/voxwall-fuzz-bench.XXXXXX")
trap 'rm -rf "$VOXWALL_FUZZ_SCRATCH"' EXIT
echo "fuzz: $per s per target ($*), $FUZZ_JOBS jobs; findings in $FUZZ_FINDINGS"

for t in "$@"; do
  mkdir -p "$FUZZ_FINDINGS/$t" "$FUZZ_WORK/$t"
  log=$FUZZ_FINDINGS/$t.log
  dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="fuzz/dict/$t.dict")
  "$FUZZ_BUILD/fuzz/fuzz_$t" "${dict[@]}" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
    -max_total_time="$per" -fork="$FUZZ_JOBS" -ignore_crashes=1 -ignore_ooms=1 \
    -ignore_timeouts=1 -print_final_stats=1 -artifact_prefix="$FUZZ_FINDINGS/$t/" \
    "$FUZZ_WORK/$t" "fuzz/corpus/$t" >"$log" 2>&1 || true
done

printf '\n%-9s %10s %9s %7s %7s %6s %6s %5s %7s\n' target execs execs/s cov ft corpus crash oom timeout
for t in "$@"; do
  log=$FUZZ_FINDINGS/$t.log
  # Fork mode's progress lines: "#N: cov: C ft: F corp: K exec/s E oom/timeout/crash: a/b/c"
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  execs=$(sed -n 's/^#\([0-9]*\).*/\1/p' <<<"$last")
  # (its exec/s is the last job's: the average is execs / time)
  secs=$(sed -n 's/.* time: \([0-9]*\)s.*/\1/p' <<<"$last")
  rate=$([ -n "$execs" ] && [ "${secs:-0}" -gt 0 ] && echo $((execs / secs)))
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")
  n() { find "$FUZZ_FINDINGS/$t" -name "$1-*" | wc -l; }
  printf '%-9s %10s %9s %7s %7s %6s %6s %5s %7s\n' "$t" "${execs:-?}" "${rate:-?}" "${cov:-?}" \
    "${ft:-?}" "${corp:-?}" "$(n crash)" "$(n oom)" "$(n timeout)"
done
echo "fuzz: findings in $FUZZ_FINDINGS/<target>/ (logs: $FUZZ_FINDINGS/<target>.log)"
