#!/bin/sh
# Tessellation throughput (benchmarks/tessellation_bench.cpp): builds wetpack_bench_tess in
# BUILD_DIR (default build/) and runs N = 2500, 20000, 160000 grains on 1 rank and N = 160000
# on 2 ranks; prints a markdown table of radical Voronoi cells per second. Target ≥ 2e5 cells/s
# per core.
#   benchmarks/tessellation_bench.sh [build-dir]
#   TESS_RUNS="1 3 1/2 4 1" TESS_OUT=FILE benchmarks/tessellation_bench.sh build   (tiny)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=${1:-$root/build}
exe=$build/benchmarks/wetpack_bench_tess
cmake --build "$build" --target wetpack_bench_tess >/dev/null
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
run() {  # ranks k reps
  mpiexec --oversubscribe -n "$1" "$exe" "$2" "$3" < /dev/null | sed -n 's/^RESULT //p'
}
# TESS_RUNS: "ranks k reps" triples separated by '/' (the ctest tiny mode: "1 3 1/2 4 1")
out=${TESS_OUT:-$build/tessellation_bench.out}
mkdir -p "$(dirname "$out")"
echo "${TESS_RUNS:-1 5 5/1 10 3/1 20 1/2 20 1}" | tr '/' '\n' | while read -r ranks k reps; do
  run "$ranks" "$k" "$reps"
done > "$out"
csv=${out%.out}.csv # the same rows as CSV (the tiny mode checks them)
{
  echo "grains,ranks,seconds,cells_per_s_rank,cells_per_s,voro_share,ghosts_per_rank"
  sed 's/[A-Za-z_]*=//g' "$out" | awk '{ printf "%d,%d,%s,%s,%s,%s,%d\n", $1, $2, $3, $4, $5, $6, $7 }'
} > "$csv"
echo "| grains | ranks | tessellate (s) | cells/s per rank | cells/s total | voro++ share | ghosts per rank |"
echo "|---|---|---|---|---|---|---|"
sed 's/[A-Za-z_]*=//g' "$out" |
  awk '{ printf "| %d | %d | %.3f | %.2e | %.2e | %.0f %% | %d |\n", $1, $2, $3, $4, $5, 100 * $6, $7 }'
