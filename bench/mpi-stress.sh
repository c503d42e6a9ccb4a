#!/usr/bin/env bash
# bench/mpi-stress.sh — runs the MPI tests N times (default 20) under CPU load, to show that
# they hold on a loaded machine. The load: `stress --cpu C` (Debian's
# `stress`; default C = the number of cores), bounded by --timeout and stopped at the end;
# without stress, C `yes > /dev/null` loops. Each run is bounded too (10 min).
#   bench/mpi-stress.sh [BUILD_DIR] [N] [GTEST_FILTER]
set -u
build=${1:-build}
n=${2:-20}
filter=${3:-*}
cpus=${STRESS_CPUS:-$(nproc)}
out=${OUT_DIR:-$(mktemp -d /tmp/voxwall-mpi-stress.XXXXXX)}
pids=()
if command -v stress >/dev/null; then
    stress --cpu "$cpus" --timeout $((n * 600)) >/dev/null 2>&1 &
    pids+=($!)
else
    for _ in $(seq "$cpus"); do
        timeout $((n * 600)) yes >/dev/null &
        pids+=($!)
    done
fi
trap 'for p in "${pids[@]}"; do pkill -P "$p" 2>/dev/null; kill "$p" 2>/dev/null; done' EXIT
pass=0
for i in $(seq "$n"); do
    t0=$(date +%s)
    LP_NUM_THREADS=1 timeout -k 10 600 "$build/tests/cluster_mpi_tests" --gtest_filter="$filter" \
        </dev/null >"$out/run$i.log" 2>&1
    rc=$?
    failed=$(grep -E '^\[  FAILED  \] [A-Za-z]+\.' "$out/run$i.log" | sort -u | awk '{print $4}' | tr '\n' ' ')
    [ "$rc" = 0 ] && pass=$((pass + 1))
    echo "run $i: exit $rc, $(($(date +%s) - t0)) s, load $(cut -d' ' -f1 /proc/loadavg) ${failed:+failed: $failed}"
done
echo "$pass of $n runs passed (logs in $out)"
