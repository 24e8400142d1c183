#!/usr/bin/env bash
# Developer check that a refactor changes no result: builds REV (default origin's main, or
# `main`) in a temporary worktree and the working tree in build/, runs the same cases with
# both, and compares their retention.csv bit for bit.
#   tests/regression/golden.sh [--rev REV] [--quick]
# Cases: the default scene (fig3b 0.1-0.9), a capdem run and a homogeneous run; --quick uses
# the 500-grain sample and short windows instead (a few seconds each).
set -euo pipefail
cd "$(dirname "$0")/../.."
rev=main quick=0
while [ $# -gt 0 ]; do
  case "$1" in
    --rev) rev=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    *) echo "usage: $0 [--rev REV] [--quick]" >&2; exit 2 ;;
  esac
done
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d /tmp/wetpack-golden.XXXXXX)
git worktree add -q --detach "$work/src" "$rev"
trap 'git worktree remove --force "$work/src"; rm -rf "$work"' EXIT
cmake -S "$work/src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" -j "$(nproc)" --target wetpack >/dev/null
cmake --build build -j "$(nproc)" --target wetpack >/dev/null
if [ $quick -eq 1 ]; then
  base=(-packing_n 500 -packing_aspect 1,1,2.5 -quiet -output_plots 0)
  cases=("boundary:${base[*]} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1"
         "homogeneous:${base[*]} -load_mode homogeneous -scan_s_min 0.3 -scan_s_max 0.7 -scan_cycles 1"
         "capdem:-options_file inputs/capdem.opts ${base[*]} -scene_windows 0.45,0.55 -scene_angles 5,60 -scan_cycles 1")
else
  base=(-quiet -output_plots 0)
  cases=("default:-options_file inputs/fig3b.opts -scene_run 0 ${base[*]}"
         "homogeneous:${base[*]} -load_mode homogeneous -scan_s_min 0.1 -scan_s_max 0.9 -scan_cycles 1"
         "capdem:-options_file inputs/capdem.opts ${base[*]} -scene_run 1 -scan_cycles 1")
fi
status=0
for c in "${cases[@]}"; do
  name=${c%%:*}; read -r -a args <<<"${c#*:}"
  for side in ref new; do
    exe=build/wetpack; [ $side = ref ] && exe="$work/build/wetpack"
    # One packing cache per side: a run from a packing it just built and a run from the cached
    # copy differ in the last bits, so both sides must take the same path.
    "$exe" "${args[@]}" -packing_cache_dir "$work/packings-$side" -output_dir "$work/$side-$name" >/dev/null
  done
  if cmp -s "$work/ref-$name/retention.csv" "$work/new-$name/retention.csv"; then
    echo "identical  $name ($(grep -vc '^#' "$work/new-$name/retention.csv") rows)"
  else
    echo "DIFFERENT  $name: $(/usr/bin/python3 src/plot/loop_error.py "$work/new-$name" "$work/ref-$name") loop error"
    status=1
  fi
done
exit $status
