#!/bin/sh
# DEM throughput: compiles benchmarks/dem_throughput.cpp against an existing build of the DEM
# layer (wetpack_dem and the layers below it; default build/, or $1) and runs the compaction
# of N dense Hertz spheres (default 2500; more sizes via N_LIST) on one core, then the dense
# frictional phase alone (DENSE_STEPS steps, default 4000). Prints particle-steps per second
# (wall and CPU; the CPU figure is the one to quote on a shared machine) and a checksum of the
# compacted packing and of the state after the dense phase. Target ≥ 1e7 in the dense
# frictional phase.
# With a second build directory (BASE, e.g. a build of the previous revision) both are built
# (each against the headers of its own source tree, the benchmark source of this one) and
# run alternately in the same invocation, so before/after share the machine's load, and
# the checksums say whether the packings are bit-identical.
# Writes benchmarks/results/dem_throughput.csv and dem_throughput.png.
#   benchmarks/dem_throughput.sh [build-dir [base-build-dir]]
#   N_LIST="2500 10000" benchmarks/dem_throughput.sh build build-base
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=${1:-$root/build}
base=${2:-}
out=${RESULTS_DIR:-$here/results}
mkdir -p "$out"
compile() {  # build-dir exe: headers from the build's own source tree (its CMakeCache.txt)
  src=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$1/CMakeCache.txt" 2>/dev/null || true)
  src=${src:-$root}
  libs=""
  for layer in dem parallel geometry core_petsc core; do
    lib=$1/libwetpack_$layer.a
    [ -f "$lib" ] || { echo "no $lib: build wetpack_dem first (cmake --build $1 --target wetpack_dem)" >&2; exit 2; }
    libs="$libs $lib"
  done
  mpicxx -std=c++20 -O3 -DNDEBUG -DOMPI_SKIP_MPICXX -I"$src/include" $(pkg-config --cflags PETSc) \
    "$here/dem_throughput.cpp" $libs -lvoro++ $(pkg-config --libs PETSc) -o "$2"
}
compile "$build" "$build/dem_throughput"
[ -z "$base" ] || compile "$base" "$base/dem_throughput"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
csv=$out/dem_throughput.csv
echo "build,grains,steps,protocol_wall,protocol_cpu,dense_wall,dense_cpu,checksum,dense_checksum,load1" > "$csv"
run() {  # label exe n
  log=$(mpiexec -n 1 "$2" "$3" 1 "${DENSE_STEPS:-4000}")
  echo "$log" | sed "s/^/[$1] /"
  load=$(cut -d' ' -f1 /proc/loadavg)
  echo "$log" | awk -v b="$1" -v n="$3" -v load="$load" '
    /^steps growth/ { steps = $3 + $5 }
    /^throughput/ { pw = $2; pc = $7; gsub(/[()]/, "", pc) }
    /^checksum/ { cs = $2 }
    /^dense throughput/ { dw = $3; dc = $8 }
    /^dense checksum/ { dcs = $3 }
    END { printf "%s,%d,%d,%s,%s,%s,%s,%s,%s,%s\n", b, n, steps, pw, pc, dw, dc, cs, dcs, load }' >> "$csv"
}
for n in ${N_LIST:-2500}; do
  [ -z "$base" ] || run base "$base/dem_throughput" "$n"
  run new "$build/dem_throughput" "$n"
done
cat "$csv"
/usr/bin/python3 "$here/plot_dem_throughput.py" "$csv" "$out/dem_throughput.png"
