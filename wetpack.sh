#!/usr/bin/env bash
# wetpack set-up, build and run.
#   ./wetpack.sh run  [wetpack options]   install missing packages, build (Release), run the default scene
#   ./wetpack.sh test [ctest options]     install missing packages, build, run the whole ctest suite
#   ./wetpack.sh build                    install missing packages and build only
#   ./wetpack.sh fit RUN_DIR [args]       van Genuchten hysteresis parameters of a run (MOOSE,
#                                         PFLOTRAN, HYDRUS names; src/plot/fit_hysteresis.py)
#   ./wetpack.sh render [RUN_DIR] [args]  ParaView pictures of a run's stage snapshots (Fig. 7),
#                                         default RUN_DIR out/fig3b; needs the optional packages
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(build-essential cmake pkg-config git petsc-dev libopenmpi-dev openmpi-bin
          libeigen3-dev libhdf5-openmpi-dev voro++-dev catch2 python3-matplotlib python3-scipy python3-numpy
          clang-format)

# Optional, only for `render` (never installed by run/test/build).
OPTIONAL_PACKAGES=(paraview python3-paraview xvfb)

install_missing() {
  local missing=()
  local wanted=("${@:-${PACKAGES[@]}}")
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "wetpack.sh: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "wetpack.sh: missing packages and not root; install them: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

build() {
  install_missing
  if [ ! -f build/CMakeCache.txt ]; then
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  cmake --build build -j "$(nproc)"
}

# Open MPI refuses to run as root without these; more ranks than cores needs oversubscribe.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1

cmd="${1:-run}"
shift || true
case "$cmd" in
  build) build ;;
  run)
    build
    # The default scene: fig3b's 0.1-0.9 window; its previous default output is replaced.
    ./build/wetpack -options_file inputs/fig3b.opts -scene_run 0 -overwrite "$@"
    ;;
  test)
    build
    ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 900 "$@"
    ;;
  fit)
    install_missing
    /usr/bin/python3 src/plot/fit_hysteresis.py "$@"
    ;;
  render)
    # pvbatch renders off screen in a virtual X server; the run directory is not changed
    # except for RUN_DIR/render/.
    install_missing "${OPTIONAL_PACKAGES[@]}"
    run_dir="${1:-out/fig3b}"
    shift || true
    xvfb-run -a -s "-screen 0 1600x1200x24" pvbatch src/plot/wetpack_render.py "$run_dir" "$@"
    ;;
  *) echo "usage: $0 run|test|build|fit|render [args]" >&2; exit 2 ;;
esac
