#!/usr/bin/env bash
# Fig. 3b and Fig. 3c loops with Soulié's force and with the exact (Young–Laplace) bridge
# law side by side (issue 13 part 2).
#   benchmarks/bridge_law/compare_laws.sh BUILD_DIR WORK_DIR [SCENES] [wetpack options...]
# SCENES: comma list, default fig3b,fig3c. Extra options reduce the runs, e.g.
#   -packing_n 500 -scan_cycles 1
# Writes WORK_DIR/<scene>_<law>/ and benchmarks/results/bridge_law_loops.png.
set -euo pipefail
build="${1:?BUILD_DIR}"; work="${2:?WORK_DIR}"; scenes="${3:-fig3b,fig3c}"
shift 3 || shift $#
here="$(cd "$(dirname "$0")" && pwd)"; root="$here/../.."
mkdir -p "$work"
dirs=()
for scene in ${scenes//,/ }; do
  for law in soulie exact; do
    out="$work/${scene}_${law}"
    [ -f "$out/.done" ] || {
      "$build/wetpack" -options_file "$root/inputs/$scene.opts" -bridge_law "$law" \
        -output_dir "$out" -overwrite -output_plots 0 -quiet "$@"
      touch "$out/.done"
    }
    dirs+=("$scene:$law:$out")
  done
done
/usr/bin/python3 "$here/plot_laws.py" "$root/benchmarks/results/bridge_law_loops.png" "${dirs[@]}"
