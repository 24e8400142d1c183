#!/bin/sh
# Structure factor of tiled packings at the tile wavevectors (benchmarks/structure_factor.py):
# an untiled packing of N grains (default 500, box 1:1:2.5), its TILES copies (default 2,2,1)
# exact and relaxed from each radius scale of RELAX_LIST (default "0.95 0.9 0.8"), and an
# independently generated packing of the tiled size (same box shape as the tiled one) as the
# "untiled level" at the same wavevectors. Writes benchmarks/results/tile_structure.csv and
# tile_structure.png (mean S over the 62 wavevectors 2π(m/L_tile), |m_i| ≤ 2, one of each ±m).
#   benchmarks/tile_structure.sh [build-dir]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=$(cd "${1:-$root/build}" && pwd)
out=${RESULTS_DIR:-$here/results}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
n=${N:-500}
tiles=${TILES:-2,2,1}
tx=$(echo "$tiles" | cut -d, -f1); ty=$(echo "$tiles" | cut -d, -f2); tz=$(echo "$tiles" | cut -d, -f3)
common="-packing_n $n -packing_aspect 1,1,2.5 -packing_cache_dir $work/cache -run dry -quiet"
sf() { /usr/bin/python3 "$here/structure_factor.py" "$1" $box; }
csv=$out/tile_structure.csv
echo "packing,grains,mean_S,n_k,seconds,load1" > "$csv"
row() {  # label csv-file seconds
  set -- "$1" "$2" "$3" "$(sf "$2")"
  echo "$1,$(($(wc -l < "$2") - 2)),$(echo "$4" | tr ' ' ','),$3,$(cut -d' ' -f1 /proc/loadavg)" >> "$csv"
  tail -n 1 "$csv"
}
timed() {  # label extra-options...
  label=$1; shift
  t0=$(date +%s.%N)
  (cd "$work" && "$build/wetpack" $common -output_dir "$work/$label" -packing_export "$work/$label.csv" "$@" > "$work/$label.log")
  echo "$(date +%s.%N) - $t0" | bc
}
secs=$(timed untiled)
box=$(head -n 1 "$work/untiled.csv" | cut -d' ' -f3-5)
row untiled "$work/untiled.csv" "$secs"
secs=$(timed exact -packing_tile "$tiles")
row "exact copies" "$work/exact.csv" "$secs"
for s in ${RELAX_LIST:-0.95 0.9 0.8}; do
  secs=$(timed "relax_$s" -packing_tile "$tiles" -packing_tile_relax "$s")
  row "relaxed from $s" "$work/relax_$s.csv" "$secs"
done
# An independent packing as large as the tiled one, same shape, seed 2.
secs=$(timed independent -packing_n $((n * tx * ty * tz)) -packing_aspect "$tx,$ty,$(echo "2.5 * $tz" | bc)" -seed 2)
row "independent at tiled size" "$work/independent.csv" "$secs"
/usr/bin/python3 - "$csv" "$out/tile_structure.png" "$tiles" <<'PY'
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = list(csv.DictReader(open(sys.argv[1])))
fig, ax = plt.subplots(figsize=(7, 3.8))
ax.bar(range(len(rows)), [float(r["mean_S"]) for r in rows], color=["C0", "C3"] + ["C2"] * (len(rows) - 3) + ["C7"])
ax.set_xticks(range(len(rows)))
ax.set_xticklabels([f"{r['packing']}\n{r['grains']} grains" for r in rows], fontsize=7)
ax.set_ylabel("mean S(k) at tile wavevectors")
ax.set_title(f"tiles {sys.argv[3]}: exact copies add in phase; relaxation removes it (load {rows[-1]['load1']})", fontsize=9)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
PY
