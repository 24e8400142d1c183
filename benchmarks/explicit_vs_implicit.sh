#!/usr/bin/env bash
# The explicit baseline against the implicit solve at the authors' settings (MODEL.md §4–§5):
# boundary driving dp = 0.01, window 0.4-0.6, explicit dt = 0.01 without the authors' caps.
# Usage: benchmarks/explicit_vs_implicit.sh BUILD_DIR OUT_DIR [N] [T_MAX]
set -u
build=${1:?build dir}; out=${2:?output dir}; n=${3:-2500}; tmax=${4:-200}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$out"
common=(-packing_n "$n" -packing_cache_dir "$out/packings" -load_delta_p 0.01 -scan_s_min 0.4
        -scan_s_max 0.6 -scan_cycles 1 -scan_max_time "$tmax" -quiet -output_plots 0 -overwrite)
echo "| scheme | dt | outcome | simulated time | steps | wall s |"
echo "|---|---|---|---|---|---|"
for scheme in explicit implicit; do
  start=$(date +%s.%N)
  log="$out/$scheme.log"
  "$build/wetpack" "${common[@]}" -transport_scheme "$scheme" -dt_initial 0.01 \
      -output_dir "$out/$scheme" > "$log" 2>&1
  status=$?
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  rows=$(($(wc -l < "$out/$scheme/retention.csv") - 1))
  t=$(tail -n 1 "$out/$scheme/retention.csv" | cut -d, -f1)
  if [ $status -eq 0 ]; then outcome="ran to t_max or end"; else outcome=$(grep -o 'explicit scheme left[^;]*\|failed[^;]*' "$log" | head -n 1); fi
  printf '| %s | 0.01 (implicit: adaptive) | %s | %.4g | %d | %.1f |\n' "$scheme" "$outcome" "$t" "$rows" "$wall"
done
