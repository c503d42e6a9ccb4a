#!/usr/bin/env bash
# Runs every paper-reproduction measurement in turn (one heavy step at a time), then the plots.
#   bench/paper/run_all.sh        (about 30 min on the shared 2-core machine; WORK needs ~6 GB)
set -euo pipefail
cd "$(dirname "$0")"
./table1.sh
CACHES=warm ./fig7.sh skull mandible toga mri
./fig8.sh
./scale.sh
CACHES=cold ./fig7.sh mandible toga
CACHES=warm ./fig7.sh skull mandible toga mri    # a second warm run: Fig. 7 shows the mean and range
./plot.sh
