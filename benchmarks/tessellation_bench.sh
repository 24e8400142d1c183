#!/bin/sh
# Tessellation throughput (benchmarks/tessellation_bench.cpp): builds wetpack_bench_tess in
# BUILD_DIR (default build/) and runs N = 2500, 20000, 160000 grains on 1 rank and N = 160000
# on 2 ranks; prints a markdown table of radical Voronoi cells per second. Target ≥ 2e5 cells/s
# per core.
#   benchmarks/tessellation_bench.sh [build-dir]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=${1:-$root/build}
exe=$build/benchmarks/wetpack_bench_tess
cmake --build "$build" --target wetpack_bench_tess >/dev/null
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
run() {  # ranks k reps
  mpiexec --oversubscribe -n "$1" "$exe" "$2" "$3" | sed -n 's/^RESULT //p'
}
{
  run 1 5 5
  run 1 10 3
  run 1 20 1
  run 2 20 1
} > "$build/tessellation_bench.out"
echo "| grains | ranks | tessellate (s) | cells/s per rank | cells/s total | voro++ share | ghosts per rank |"
echo "|---|---|---|---|---|---|---|"
sed 's/[A-Za-z_]*=//g' "$build/tessellation_bench.out" |
  awk '{ printf "| %d | %d | %.3f | %.2e | %.2e | %.0f %% | %d |\n", $1, $2, $3, $4, $5, 100 * $6, $7 }'
