#!/usr/bin/env bash
# Cross-builds proxbase for arm64 robot computers into build-arm64/ (Debian's cross compiler,
# cmake/toolchains/aarch64-linux-gnu.cmake; the packages: scripts/install_deps.sh --arm64).
# Every target by default; arguments are passed to `cmake --build` (e.g. --target engine_test).
# -Werror when CI=true, like scripts/build.sh. `ctest --test-dir build-arm64 -L unit` runs the
# tests under qemu-aarch64-static; `cpack` in build-arm64/ makes proxbase_*_arm64.deb.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
[[ "${CI:-}" == true ]] && werror=ON
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake \
  -DPROXBASE_WERROR=$werror ${PROXBASE_CMAKE_ARGS:-} >/dev/null
cmake --build build-arm64 -j "$jobs" "$@"
