#!/usr/bin/env bash
# Benchmark: each input reader's throughput against `cat` of the same files.
#
#   bench/io_readers.sh [X,Y,Z] [workdir]     (default 512,512,2048 uint16 = 1 GiB of voxels)
#
# Generates the same synthetic volume in every format (io_tests' disabled generator: libtiff,
# libpng, GDCM, zlib), then per format: `cat` of its files to /dev/null, and a full read through
# openVolume in 32-slice slabs. Both read warm from the page cache (the generator just wrote the
# files, and cat runs first). Prints a Markdown table for docs/BENCHMARKS.md.
#
# Zarr: the same volume written by python-zarr (bench/zarr_python.py: blosc-lz4 with shuffle,
# zstd, uncompressed; chunks 64^3). For each array, ROUNDS (default 3) alternating rounds of
# `cat` of its chunk files, the voxwall reader, and python-zarr reading the same array in the
# same 32-slice slabs; the medians are printed in a second table.
#
#   FORMATS="vol.nii png ..." limits the first table to those formats (FORMATS=" ": none).
set -euo pipefail
DIMS=${1:-512,512,2048}
WORK=${2:-/tmp/voxwall-io-bench}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
TESTS=$BUILD/tests/io_tests
[ -x "$TESTS" ] || { echo "build io_tests first (ninja -C $BUILD io_tests)" >&2; exit 1; }
rm -rf "$WORK"; mkdir -p "$WORK"
gen_start=$(date +%s)
VOXWALL_BENCH_DIR=$WORK VOXWALL_BENCH_DIMS=$DIMS "$TESTS" --gtest_also_run_disabled_tests \
  --gtest_filter=ReaderBenchmark.DISABLED_Generate >/dev/null
/usr/bin/python3 "$ROOT/bench/zarr_python.py" write "$WORK/vol.raw" "$DIMS" "$WORK"
gen_s=$(( $(date +%s) - gen_start ))
ROUNDS=${ROUNDS:-3}
FORMATS=${FORMATS:-vol.nii vol.nii.gz vol.nhdr stack.tif tiff tiff-deflate png dicom}

files_of() {  # the files a reader of $1 reads
  case $1 in
    *.nhdr) echo "$1" "${1%.nhdr}.raw" ;;
    *) if [ -d "$1" ]; then find "$1" -type f | sort; else echo "$1"; fi ;;
  esac
}

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM; load average at start $(cut -d' ' -f1 /proc/loadavg)"
echo "Input: synthetic $DIMS uint16 ($(echo "$DIMS" | awk -F, '{printf "%.0f", $1*$2*$3*2/1e6}') MB of voxels), generated in ${gen_s} s"
echo
echo "| input | files MB | cat s | cat MB/s | reader s | reader MB/s of voxels | reader / cat (time) | reader peak RSS MB |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for input in $FORMATS; do
  p=$WORK/$input
  mapfile -t files < <(files_of "$p" | tr ' ' '\n')
  fbytes=$(cat "${files[@]}" | wc -c)
  t0=$(date +%s.%N); cat "${files[@]}" >/dev/null; t1=$(date +%s.%N)
  cat_s=$(echo "$t1 - $t0" | bc)
  out=$( { /usr/bin/time -f "RSS %M" env VOXWALL_BENCH_INPUT="$p" "$TESTS" --gtest_also_run_disabled_tests \
           --gtest_filter=ReaderBenchmark.DISABLED_Read; } 2>&1 )
  read -r _ vbytes read_s _ <<<"$(grep '^RESULT' <<<"$out")"
  rss=$(grep '^RSS' <<<"$out" | awk '{print int($2/1024)}')
  printf "| %s | %.0f | %.2f | %.0f | %.2f | %.0f | %.1fx | %s |\n" "$input" "$(echo "$fbytes/1000000" | bc -l)" \
    "$cat_s" "$(echo "$fbytes/1000000/$cat_s" | bc -l)" "$read_s" "$(echo "$vbytes/1000000/$read_s" | bc -l)" \
    "$(echo "$read_s/$cat_s" | bc -l)" "$rss"
done

median() { sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
echo
echo "Zarr (chunks 64^3, python-zarr $(/usr/bin/python3 -c 'import zarr; print(zarr.__version__)'), $ROUNDS alternating rounds, medians):"
echo
echo "| array | chunk files MB | cat s | voxwall reader s | python-zarr s | voxwall / cat (time) | voxwall / python-zarr (time) | voxwall peak RSS MB | python peak RSS MB |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
for input in zarr-blosc-lz4.zarr zarr-zstd.zarr zarr-raw.zarr; do
  p=$WORK/$input
  mapfile -t files < <(find "$p" -type f ! -name '.z*' | sort)
  fbytes=$(cat "${files[@]}" | wc -c)
  cats=() ours=() pys=()
  for _ in $(seq "$ROUNDS"); do
    t0=$(date +%s.%N); cat "${files[@]}" >/dev/null; t1=$(date +%s.%N)
    cats+=("$(echo "$t1 - $t0" | bc)")
    out=$( { /usr/bin/time -f "RSS %M" env VOXWALL_BENCH_INPUT="$p" "$TESTS" --gtest_also_run_disabled_tests \
             --gtest_filter=ReaderBenchmark.DISABLED_Read; } 2>&1 )
    ours+=("$(grep '^RESULT' <<<"$out" | awk '{print $3}')")
    rss=$(grep '^RSS' <<<"$out" | awk '{print int($2/1024)}')
    out=$( { /usr/bin/time -f "RSS %M" /usr/bin/python3 "$ROOT/bench/zarr_python.py" read "$p"; } 2>&1 )
    pys+=("$(grep '^RESULT' <<<"$out" | awk '{print $3}')")
    pyrss=$(grep '^RSS' <<<"$out" | awk '{print int($2/1024)}')
  done
  cat_s=$(printf '%s\n' "${cats[@]}" | median)
  our_s=$(printf '%s\n' "${ours[@]}" | median)
  py_s=$(printf '%s\n' "${pys[@]}" | median)
  printf "| %s | %.0f | %.2f | %.2f | %.2f | %.1fx | %.2fx | %s | %s |\n" "$input" "$(echo "$fbytes/1000000" | bc -l)" \
    "$cat_s" "$our_s" "$py_s" "$(echo "$our_s/$cat_s" | bc -l)" "$(echo "$our_s/$py_s" | bc -l)" "$rss" "$pyrss"
done
rm -rf "$WORK"
