# bench/paper/common.sh — shared helpers for the paper-reproduction scripts (sourced, not run).
#
# VOXWALL: the voxwall binary (default build-bench/voxwall, then build/voxwall).
# WORK:    scratch folder for volumes and stores (default /tmp/voxwall-paper); multi-GB.
# RESULTS: where the .tsv results go (default bench/paper/results).
set -euo pipefail
PAPER_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$PAPER_DIR/../.." && pwd)
if [[ -z ${VOXWALL:-} ]]; then
  VOXWALL=$ROOT/build-bench/voxwall
  [[ -x $VOXWALL ]] || VOXWALL=$ROOT/build/voxwall
fi
WORK=${WORK:-/tmp/voxwall-paper}
RESULTS=${RESULTS:-$PAPER_DIR/results}
PY=/usr/bin/python3            # Debian's python3 (numpy), not a pyenv shim
mkdir -p "$WORK" "$RESULTS"

# The paper's data sets, as 8-bit synthetic volumes of the same dimensions (voxwall synth).
declare -A DIMS=([skull]=256,256,113 [mandible]=1024,1024,374 [toga]=1024,1024,753)

# measure LABEL CMD...: runs CMD, prints "LABEL wall_s cpu_s maxrss_kb" (GNU time; cpu = user+sys).
measure() {
  local label=$1; shift
  /usr/bin/time -o "$WORK/time.txt" -f "%e %U %S %M" "$@" >"$WORK/last.out" 2>"$WORK/last.err" || {
    echo "FAILED: $*" >&2; cat "$WORK/last.err" >&2; return 1; }
  local wall user sys rss
  read -r wall user sys rss <"$WORK/time.txt"
  echo "$label $wall $(echo "$user + $sys" | bc) $rss"
}

# machine_line: one line naming the machine and its load average now.
machine_line() {
  echo "$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM, $(. /etc/os-release; echo "$PRETTY_NAME"), load average $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%Y-%m-%dT%H:%MZ), voxwall $(git -C "$ROOT" rev-parse --short HEAD)"
}

# synth NAME: makes $WORK/NAME.raw (the paper's dims for NAME) unless it is there.
synth() {
  local name=$1
  [[ -f $WORK/$name.raw ]] || "$VOXWALL" synth "$WORK/$name.raw" --dims "${DIMS[$name]}" --force --no-progress >/dev/null
}

# store NAME DEPTH [LEVELS]: makes $WORK/stores/NAME-dDEPTH-lLEVELS unless it is there; prints its path.
store() {
  local name=$1 depth=$2 levels=${3:-3}
  local s=$WORK/stores/$name-d$depth-l$levels
  if [[ ! -f $s/manifest.json ]]; then
    mkdir -p "$WORK/stores"
    if [[ $name == mri ]]; then
      "$VOXWALL" convert /usr/share/mricron/templates/ch2.nii.gz "$s" --depth "$depth" --levels "$levels" --force --no-progress >/dev/null
    else
      synth "$name"
      "$VOXWALL" convert "$WORK/$name.raw" "$s" --dims "${DIMS[$name]}" --type uint8 --depth "$depth" --levels "$levels" --force --no-progress >/dev/null
    fi
  fi
  echo "$s"
}

# evict FILE|DIR...: drop these files' pages from the page cache (posix_fadvise DONTNEED; no
# privileges needed, other processes' caches untouched) so that the next read comes from disk.
evict() {
  "$PY" - "$@" <<'PYEOF'
import os, sys
for root in sys.argv[1:]:
    paths = [root] if os.path.isfile(root) else [os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs]
    for p in paths:
        fd = os.open(p, os.O_RDONLY)
        os.fdatasync(fd)  # dirty pages cannot be dropped
        os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
        os.close(fd)
PYEOF
}
