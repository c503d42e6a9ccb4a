#!/usr/bin/env bash
# bench/gather_cost.sh [GHZ] — builds bench/gather_cost.cpp for this CPU (-march=native; needs
# AVX-512) and prints what each gather form costs (a Markdown table; GHZ, default 2.1, turns ns
# into cycles). docs/BENCHMARKS.md "The CPU renderer's SIMD loop".
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
grep -qw avx512f /proc/cpuinfo || { echo "gather_cost: this CPU has no AVX-512" >&2; exit 2; }
bin=$(mktemp /tmp/voxwall-gather-cost.XXXXXX)
trap 'rm -f "$bin"' EXIT
"${CXX:-c++}" -O2 -march=native -std=c++20 "$here/gather_cost.cpp" -o "$bin"
"$bin" "${1:-2.1}"
echo "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u +%Y-%m-%dT%H:%MZ)"
