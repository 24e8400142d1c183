#!/bin/sh
# Driving-strength study: loop area against driving strength for a fixed contact angle (45-45)
# and for contact-angle hysteresis (5-60), under boundary loading (fixed flux K0 A dp per
# boundary bridge, several -load_delta_p) and homogeneous loading (several -load_rate).
# Window 0.4-0.6, 2 loops, the area of the last loop (benchmarks/study/loop_area.py).
#
# Usage: driving_study.sh BUILD_DIR OUT_DIR [N]
#   N grains (default 500). Writes OUT_DIR/study.csv with columns
#   loading,angles,strength,loop_area,fixed_to_dynamic_ratio (ratio of the 45-45 area to the
#   5-60 area at the same loading and strength), OUT_DIR/timings.csv (wall seconds and steps
#   of each run), one run directory per case under OUT_DIR/runs/, and OUT_DIR/study.png.
#   The boundary-loading loop of a fixed angle grows with the column height: compare samples of
#   the same height (the default scene's box 2:1:8.3333 with 2500 grains is 41.7 diameters tall;
#   N=500 at 1,1,2.5 only 13.7; N=1000 at 1,1,8.3333 is as tall as the default).
#   Runs whose directory already holds a finished run are reused (STUDY_FORCE=1 reruns them).
#
# Environment (all optional):
#   STUDY_DELTA_P   boundary strengths        (default "0.01 0.005 0.0025 0.00125")
#   STUDY_RATES     homogeneous dS_r/dt       (default "0.001 0.0005 0.00025 0.000125")
#   STUDY_ANGLES    theta_min-theta_max pairs (default "45-45 5-60"; the ratio needs both)
#   STUDY_WINDOW    S_min,S_max               (default "0.4,0.6")
#   STUDY_CYCLES    loops                     (default 2)
#   STUDY_ASPECT    box aspect                (default 1,1,2.5 for N <= 700, else 1,1,3)
#   STUDY_CACHE     packing cache directory   (default OUT_DIR/packings)
#   STUDY_LAUNCH    prefix for the executable, e.g. "mpirun -n 2" (default: none, one rank)
#   STUDY_EXTRA     further wetpack options for every run
#   PYTHON          interpreter (default /usr/bin/python3)
set -eu

if [ $# -lt 2 ] || [ $# -gt 3 ]; then
  echo "usage: $0 BUILD_DIR OUT_DIR [N]" >&2
  exit 2
fi
BUILD=$1
OUT=$2
N=${3:-500}
WP=$BUILD/wetpack
PY=${PYTHON:-/usr/bin/python3}
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
PLOT=$REPO/src/plot/wetpack_plot.py

if [ ! -x "$WP" ]; then
  echo "$0: $WP: no wetpack executable" >&2
  exit 2
fi
case $N in
  ''|*[!0-9]*) echo "$0: N must be a positive integer, got '$N'" >&2; exit 2 ;;
esac

DELTA_P=${STUDY_DELTA_P:-"0.01 0.005 0.0025 0.00125"}
RATES=${STUDY_RATES:-"0.001 0.0005 0.00025 0.000125"}
ANGLES=${STUDY_ANGLES:-"45-45 5-60"}
WINDOW=${STUDY_WINDOW:-0.4,0.6}
CYCLES=${STUDY_CYCLES:-2}
if [ "$N" -le 700 ]; then ASPECT=${STUDY_ASPECT:-1,1,2.5}; else ASPECT=${STUDY_ASPECT:-1,1,3}; fi
CACHE=${STUDY_CACHE:-$OUT/packings}
LAUNCH=${STUDY_LAUNCH:-}
EXTRA=${STUDY_EXTRA:-}
SMIN=${WINDOW%,*}
SMAX=${WINDOW#*,}

mkdir -p "$OUT/runs" "$CACHE"
RESULTS=$OUT/results.tmp
: > "$RESULTS"
echo "loading,angles,strength,wall_s,steps,failed_solves,exit_status" > "$OUT/timings.csv"

# run LOADING ANGLES STRENGTH: one wetpack run, then one line loading,angles,strength,area.
run() {
  loading=$1 angles=$2 strength=$3
  tmin=${angles%-*} tmax=${angles#*-}
  dir=$OUT/runs/${loading}_t${angles}_s${strength}
  if [ "$loading" = boundary ]; then drive="-load_mode boundary -load_delta_p $strength"
  else drive="-load_mode homogeneous -load_rate $strength"; fi
  status=0
  if [ "${STUDY_FORCE:-0}" = 1 ] || ! grep -q '^# end:' "$dir/run.log" 2>/dev/null; then
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    $LAUNCH "$WP" -packing_n "$N" -packing_aspect "$ASPECT" -packing_cache_dir "$CACHE" \
      -quiet -output_plots 0 -overwrite -output_dir "$dir" \
      -water_theta_min "$tmin" -water_theta_max "$tmax" \
      -scan_s_min "$SMIN" -scan_s_max "$SMAX" -scan_cycles "$CYCLES" $drive $EXTRA \
      > "$dir.out" 2>&1 || status=$?
    wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  else
    wall=reused
  fi
  end=$(grep '^# end:' "$dir/run.log" 2>/dev/null || true)
  steps=$(echo "$end" | sed -n 's/.* after \([0-9]*\) steps.*/\1/p')
  failed=$(echo "$end" | sed -n 's/.*(\([0-9]*\) failed solves).*/\1/p')
  echo "$loading,$angles,$strength,$wall,${steps:-nan},${failed:-nan},$status" >> "$OUT/timings.csv"
  if [ "$status" -ne 0 ]; then
    echo "$0: run $dir failed (exit status $status); see $dir.out" >&2
  fi
  area=$("$PY" -c '
import sys
sys.path.insert(0, sys.argv[1])
import loop_area as la
try:
    print("%.10g" % la.loop_area(la.read_run(sys.argv[2]))["area"])
except la.LoopError as e:
    print("%s: %s" % (sys.argv[2], e), file=sys.stderr)
    print("nan")
' "$HERE" "$dir")
  echo "$loading,$angles,$strength,$area" >> "$RESULTS"
  echo "$loading $angles strength $strength: loop area $area (wall $wall s)"
}

for s in $DELTA_P; do for a in $ANGLES; do run boundary "$a" "$s"; done; done
for s in $RATES; do for a in $ANGLES; do run homogeneous "$a" "$s"; done; done

# study.csv with the fixed-to-dynamic ratio (45-45 area over 5-60 area, same loading, strength).
"$PY" - "$RESULTS" "$OUT/study.csv" <<'EOF'
import csv, math, sys
rows = [r for r in csv.reader(open(sys.argv[1])) if r]
area = {(l, a, s): float(v) for l, a, s, v in rows}
with open(sys.argv[2], "w", newline="") as f:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(["loading", "angles", "strength", "loop_area", "fixed_to_dynamic_ratio"])
    for l, a, s, v in rows:
        fixed, dyn = area.get((l, "45-45", s)), area.get((l, "5-60", s))
        ratio = fixed / dyn if fixed is not None and dyn and math.isfinite(fixed / dyn) else float("nan")
        w.writerow([l, a, s, "%.6g" % float(v), "%.6g" % ratio])
EOF
rm -f "$RESULTS"
cat "$OUT/study.csv"
"$PY" "$PLOT" study --overwrite -o "$OUT/study.png" "$OUT/study.csv"
echo "wrote $OUT/study.csv, $OUT/timings.csv and $OUT/study.png"
