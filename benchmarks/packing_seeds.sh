#!/bin/sh
# Packing protocol over seeds: generates the default packing (uniform radii 0.475-0.525,
# porosity 0.37, box shape 2:1:8.33 — 1:1:2.5 at 500 grains as in the regression tests, since
# 2:1:8.33 is too thin there — all DEM defaults) for SEEDS seeds (default 1..20) at each
# size of N_LIST (default "500 2500") with `wetpack -run dry -packing_cache 0`, and records per
# packing the DEM steps, the kinetic quenches of the relaxation (compaction.hpp), the wall time
# and whether it converged. Writes benchmarks/results/packing_seeds.csv and .png.
#   benchmarks/packing_seeds.sh [build-dir]          N_LIST=500 SEEDS="1 2 3" benchmarks/packing_seeds.sh
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=$(cd "${1:-$root/build}" && pwd)
out=${RESULTS_DIR:-$here/results}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
csv=$out/packing_seeds.csv
echo "grains,seed,status,dem_steps,quenches,packing_seconds,porosity,coordination,load1" > "$csv"
for n in ${N_LIST:-500 2500}; do
  for seed in ${SEEDS:-$(seq 1 20)}; do
    status=0
    aspect=2,1,8.3333
    [ "$n" -gt 1000 ] || aspect=1,1,2.5
    (cd "$work" && "$build/wetpack" -packing_n "$n" -packing_aspect "$aspect" -seed "$seed" -run dry -packing_cache 0 \
      -output_dir "run_${n}_$seed" > "log_${n}_$seed" 2>&1) || status=$?
    log=$work/log_${n}_$seed
    load=$(cut -d' ' -f1 /proc/loadavg)
    awk -v n="$n" -v seed="$seed" -v st="$status" -v load="$load" '
      /sample of/ { for (k = 1; k <= NF; ++k) { if ($k == "porosity") por = $(k + 1); if ($k == "coordination") { z = $(k + 1); sub(/,/, "", z) }
                    if ($k == "packing") { t = $(k + 1) } } }
      /packing protocol/ { steps = $4; q = $7 }
      END { printf "%d,%d,%s,%s,%s,%s,%s,%s,%s\n", n, seed, st == 0 ? "ok" : "failed", steps, q, t, por, z, load }' "$log" >> "$csv"
    tail -n 1 "$csv"
    [ "$status" = 0 ] || tail -n 3 "$log"
    rm -rf "$work/run_${n}_$seed"
  done
done
/usr/bin/python3 "$here/plot_packing_seeds.py" "$csv" "$out/packing_seeds.png"
