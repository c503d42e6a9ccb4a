#!/usr/bin/env bash
# Regenerates the checked-in seed corpus fuzz/corpus/<target>/ (deterministic; about 35 KB):
# the reader seeds with fuzz/make_corpus.py, the brick and manifest seeds with fuzz_seeds
# (voxwall's own encoder). Usage: fuzz/make_corpus.sh [BUILD_DIR]   (default build-fuzz)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-fuzz}
cmake --build "$build" --target fuzz_seeds
rm -rf fuzz/corpus
python3 fuzz/make_corpus.py fuzz/corpus
/usr/bin/python3 fuzz/make_zarr_seeds.py fuzz/corpus   # python3-zarr, numcodecs
ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/fuzz_seeds" fuzz/corpus
du -sh fuzz/corpus
