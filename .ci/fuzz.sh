#!/usr/bin/env bash
# CI: the libFuzzer targets of fuzz/ (docs/FUZZING.md), bounded. Builds them with clang under
# ASan + UBSan in their own build folder, runs every target once over each of its checked-in
# inputs (fuzz/corpus/<t>/ seeds and fuzz/findings/<t>/ reproducers of past findings: regression
# inputs), then fuzzes each target for FUZZ_SECONDS starting from its corpus. Fails if any input
# crashes (a signal, a sanitizer report, an uncaught non-voxwall exception, more than 2 GB
# allocated, 10 s on one input); prints execs/s and coverage per target.
#
#   FUZZ_SECONDS=24     fuzzing time per target (FUZZ_JOBS targets at a time)
#   FUZZ_JOBS=2         targets fuzzed at once (one core each)
#   FUZZ_TARGETS="..."  a subset (default: all of fuzz/CMakeLists.txt)
#   FUZZ_BUILD=build-fuzz, FUZZ_OUT=$FUZZ_BUILD/ci   (logs, new inputs, crash artifacts)
# With the defaults: 15 targets x 24 s, 2 at a time = 3 min of fuzzing, plus the build and the
# regression inputs (docs/FUZZING.md has the measured times).
set -euo pipefail
cd "$(dirname "$0")/.."

FUZZ_SECONDS=${FUZZ_SECONDS:-24}
FUZZ_JOBS=${FUZZ_JOBS:-2}
FUZZ_BUILD=${FUZZ_BUILD:-build-fuzz}
FUZZ_OUT=${FUZZ_OUT:-$FUZZ_BUILD/ci}
all_targets=$(sed -n 's/^voxwall_fuzz_target(\([a-z0-9_]*\) .*/\1/p' fuzz/CMakeLists.txt | tr '\n' ' ')
FUZZ_TARGETS=${FUZZ_TARGETS:-$all_targets}
start=$(date +%s)

# libFuzzer is in clang's runtime package (Debian: libclang-rt-dev); CI as root installs it.
if [ "$(id -u)" = 0 ] && ! dpkg -s libclang-rt-dev >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update
  apt-get install -y --no-install-recommends clang libclang-rt-dev
fi

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
mkdir -p "$FUZZ_BUILD"
cmake -S . -B "$FUZZ_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVOXWALL_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" \
  >"$FUZZ_BUILD/fuzz-configure.log" 2>&1 || { cat "$FUZZ_BUILD/fuzz-configure.log"; exit 1; }
targets=()
for t in $FUZZ_TARGETS; do targets+=("fuzz_$t"); done
cmake --build "$FUZZ_BUILD" --target "${targets[@]}" -- -j"${FUZZ_JOBS}"
built=$(date +%s)

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
rm -rf "$FUZZ_OUT"
mkdir -p "$FUZZ_OUT"
export VOXWALL_FUZZ_SCRATCH
VOXWALL_FUZZ_SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/voxwall-fuzz-ci.XXXXXX")
trap 'rm -rf "$VOXWALL_FUZZ_SCRATCH"' EXIT
LIMITS="-rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10"

# One line per failure: the sanitizer's or libFuzzer's own summary of what happened.
why() {
  local w
  w=$(grep -m1 -E '^SUMMARY: |ERROR: libFuzzer|runtime error|terminate called|==ERROR' "$1") ||
    w="exit status $2"
  # An uncaught exception: its what() is on the next line.
  [[ $w == terminate* ]] && w="$w:$(grep -m1 -A1 '^terminate called' "$1" | tail -1)"
  cut -c1-240 <<<"$w"
}

# 1. Regression: every checked-in input of every target once, in one process per target; where
#    that fails, each input in its own process, to name every input that fails.
fail=0
for t in $FUZZ_TARGETS; do
  inputs=()
  for f in fuzz/corpus/"$t"/* fuzz/findings/"$t"/*; do [ -f "$f" ] && inputs+=("$f"); done
  [ ${#inputs[@]} = 0 ] && continue
  # shellcheck disable=SC2086
  "$FUZZ_BUILD/fuzz/fuzz_$t" $LIMITS "${inputs[@]}" >"$FUZZ_OUT/regress-$t.log" 2>&1 && continue
  for f in "${inputs[@]}"; do
    log="$FUZZ_OUT/regress-$t-$(basename "$f").log"
    rc=0
    # shellcheck disable=SC2086
    "$FUZZ_BUILD/fuzz/fuzz_$t" $LIMITS "$f" >"$log" 2>&1 || rc=$?
    if [ "$rc" != 0 ]; then
      echo "FAIL $t $f: $(why "$log" "$rc")"
      fail=1
    fi
  done
done
regressed=$(date +%s)

# 2. Fuzzing: FUZZ_SECONDS per target, FUZZ_JOBS targets at a time. New inputs go to a work
#    copy of the corpus (the checked-in corpus is left alone), crashes to $FUZZ_OUT/<t>/.
fuzz_one() {
  local t=$1
  mkdir -p "$FUZZ_OUT/$t/work" "$FUZZ_OUT/$t/artifacts"
  local dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="fuzz/dict/$t.dict")
  # shellcheck disable=SC2086
  "$FUZZ_BUILD/fuzz/fuzz_$t" $LIMITS "${dict[@]}" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
    -artifact_prefix="$FUZZ_OUT/$t/artifacts/" "$FUZZ_OUT/$t/work" "fuzz/corpus/$t" \
    >"$FUZZ_OUT/$t/log" 2>&1
  echo $? >"$FUZZ_OUT/$t/rc"
}
export -f fuzz_one
export FUZZ_BUILD FUZZ_OUT FUZZ_SECONDS LIMITS
# shellcheck disable=SC2086
printf '%s\n' $FUZZ_TARGETS | xargs -P "$FUZZ_JOBS" -I{} bash -c 'fuzz_one "$1"' _ {}

printf '\n%-9s %10s %9s %7s %7s %6s  %s\n' target execs execs/s cov ft corpus result
for t in $FUZZ_TARGETS; do
  log=$FUZZ_OUT/$t/log
  rc=$(cat "$FUZZ_OUT/$t/rc" 2>/dev/null || echo 1)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")
  if [ "$rc" = 0 ]; then
    result=ok
  else
    result="CRASH $(ls "$FUZZ_OUT/$t/artifacts" | head -1): $(why "$log" "$rc")"
    fail=1
  fi
  printf '%-9s %10s %9s %7s %7s %6s  %s\n' "$t" "${execs:-?}" "${rate:-?}" "${cov:-?}" \
    "${ft:-?}" "${corp:-?}" "$result"
done
end=$(date +%s)
echo "fuzz: build $((built - start)) s, regression $((regressed - built)) s, fuzzing $((end - regressed)) s" \
  "(${FUZZ_SECONDS} s per target, ${FUZZ_JOBS} at a time); logs in $FUZZ_OUT"
if [ "$fail" != 0 ]; then
  echo "fuzz: FAILED (reproduce one: $FUZZ_BUILD/fuzz/fuzz_<target> FILE; docs/FUZZING.md)"
  exit 1
fi
echo "fuzz: OK"
