#!/usr/bin/env bash
# Installs the Debian 12 packages phasesync builds with, if any is missing. Used by run.sh and
# test.sh; safe to run again (it does nothing when everything is present, so local runs stay fast).
#   ./scripts/install-deps.sh             library, simulator, tests, examples and benchmarks: what
#                                         the main job (run.sh) builds and runs
#   ./scripts/install-deps.sh --firmware  also the Cortex-M7 firmware build with its QEMU test
#                                         (Debian's gcc-arm-none-eabi, newlib, the C++ headers
#                                         and qemu-system-arm: about 98 MB to download, 0.94 GB
#                                         installed; docs/building.md)
#   ./scripts/install-deps.sh --checks    also clang-format, for test.sh's format check
#                                         (CONTRIBUTING.md), and liburdfdom-tools: check_urdf,
#                                         which must accept the exported URDF
#                                         (docs/robot-files.md)
#   ./scripts/install-deps.sh --trainer   also the optional libtorch trainers (docs/training.md):
#                                         libtorch-dev (about 490 MB installed) and OpenBLAS, the
#                                         OpenMP build (the pthread one oversubscribes the cores;
#                                         without either, torch falls back to the reference BLAS,
#                                         10-20x slower)
#   ./scripts/install-deps.sh --python    also the Python module and its tests (docs/python.md):
#                                         pybind11, NumPy, pytest, matplotlib, and torch for the
#                                         rsl_rl checkpoint converter's tests (python3-torch is
#                                         large, about 800 MB installed); python3-git, which
#                                         rsl_rl 2.3.3 imports (the round-trip tests)
set -euo pipefail

# clang and libclang-rt-14-dev: the libFuzzer harnesses of tests/fuzz/ (docs/fuzzing.md).
packages=(cmake g++ make pkg-config libeigen3-dev catch2 libcli11-dev libbenchmark-dev
  libbullet-dev nlohmann-json3-dev clang libclang-rt-14-dev python3 python3-numpy python3-scipy)
# MuJoCo 2.2.2, the simulator's second engine (docs/robot-files.md); its CMake config names
# /usr/include/libqhull_r/, which only libqhull-dev provides (find_package fails without it).
packages+=(libmujoco-dev libqhull-dev)
for arg in "$@"; do
  case "$arg" in
    --firmware)
      packages+=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-dev
        qemu-system-arm)
      ;;
    --checks) packages+=(clang-format liburdfdom-tools) ;;
    --trainer) packages+=(libtorch-dev libopenblas0-openmp) ;;
    --python)
      packages+=(pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
        python3-torch python3-git)
      ;;
    *)
      echo "install-deps: unknown option $arg (expected --firmware, --checks, --trainer or --python)" >&2
      exit 2
      ;;
  esac
done

if ! command -v dpkg-query >/dev/null 2>&1; then
  echo "install-deps: no dpkg here (not Debian?); assuming these are installed: ${packages[*]}" >&2
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
[ "${#missing[@]}" -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing Debian packages: ${missing[*]}" >&2
  echo "install-deps: run this script as root, or install them first:" >&2
  echo "  sudo apt-get install -y --no-install-recommends ${missing[*]}" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends "${missing[@]}"
