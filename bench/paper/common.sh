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

# box_depth: the z extent of $BOX (x0,y0,z0,x1,y1,z1): the slice files a box read opens.
box_depth() { IFS=, read -r _ _ z0 _ _ z1 <<<"$BOX"; echo $((z1 - z0)); }

# Fig. 8 style loads (fig8.sh, colour.sh): REPS runs of one load, the median's row appended to
# $OUT as "part name depth level region cache wall_s cpu_s maxrss_kb bricks_read bytes_read
# out_voxels" (for the slice reader: files read instead of bricks).
median() { sort -n | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}'; }

# run_rep PART NAME DEPTH LEVEL REGION CACHE EVICT_PATH CMD...
run_rep() {
  local part=$1 name=$2 depth=$3 level=$4 region=$5 cache=$6 ev=$7; shift 7
  local rows=()
  for ((i = 0; i < REPS; i++)); do
    rm -f "$WORK/x.raw"
    [[ $cache == cold ]] && evict "$ev"
    rows+=("$(measure "$part" "$@")")
  done
  local best; best=$(printf '%s\n' "${rows[@]}" | awk '{print $2, $0}' | sort -n | awk -v n=${#rows[@]} 'NR==int((n+1)/2){print $0}')
  read -r _ _ wall cpu rss <<<"$best"
  local info bricks=- bytes=- vox=-
  info=$(cat "$WORK/last.out")
  if [[ $info =~ ([0-9]+)x([0-9]+)x([0-9]+)\ voxels.*\ ([0-9]+)\ bricks\ read,\ ([0-9]+)\ bytes\ read ]]; then
    vox=$((BASH_REMATCH[1] * BASH_REMATCH[2] * BASH_REMATCH[3])); bricks=${BASH_REMATCH[4]}; bytes=${BASH_REMATCH[5]}
  elif [[ $info =~ ^([0-9]+)\ bytes\ read.*box\ ([0-9]+)\ bytes ]]; then
    bytes=${BASH_REMATCH[1]}; vox=${BASH_REMATCH[2]}; bricks=$(echo "$region" | grep -q whole && echo "${DIMS[$name]##*,}" || box_depth)
  fi
  echo -e "$part\t$name\t$depth\t$level\t$region\t$cache\t$wall\t$cpu\t$rss\t$bricks\t$bytes\t$vox" >>"$OUT"
  rm -f "$WORK/x.raw"
}

