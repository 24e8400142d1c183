#!/bin/sh
# DEM throughput: compiles benchmarks/dem_throughput.cpp against an existing build of
# the DEM layer (wetpack_dem and the layers below it; default build/, or $1) and runs the compaction of N dense Hertz spheres
# (default 2500; more sizes via N_LIST) on one core. Prints particle-steps per second
# (wall and CPU; the CPU figure is the one to quote on a shared machine). Target ≥ 3e6.
#   benchmarks/dem_throughput.sh [build-dir]      N_LIST="2500 10000" benchmarks/dem_throughput.sh
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=${1:-$root/build}
libs=""
for layer in dem parallel geometry core_petsc core; do
  lib=$build/libwetpack_$layer.a
  [ -f "$lib" ] || { echo "no $lib: build wetpack_dem first (cmake --build $build --target wetpack_dem)" >&2; exit 2; }
  libs="$libs $lib"
done
exe=$build/dem_throughput
mpicxx -std=c++20 -O3 -DNDEBUG -DOMPI_SKIP_MPICXX -I"$root/include" $(pkg-config --cflags PETSc) \
  "$here/dem_throughput.cpp" $libs -lvoro++ $(pkg-config --libs PETSc) -o "$exe"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for n in ${N_LIST:-2500}; do
  mpiexec -n 1 "$exe" "$n" 1
done
