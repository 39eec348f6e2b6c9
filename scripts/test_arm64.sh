#!/usr/bin/env bash
# The arm64 part of the README's test command (scripts/test.sh runs it; the packages:
# scripts/install_deps.sh --arm64): cross-builds into build-arm64/ what the arm64 tests need (the
# unit test binaries of tests/CMakeLists.txt's PROXBASE_QEMU_TESTS and the package's
# programs; scripts/build_arm64.sh builds every target), runs the unit tests under
# qemu-aarch64-static (ctest, label unit: CMAKE_CROSSCOMPILING_EMULATOR) and makes and checks
# proxbase_*_arm64.deb (tests/package: dpkg-deb, aarch64 executables, `proxbase config check`
# under qemu). Arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
[[ "${CI:-}" == true ]] && werror=ON
jobs=$(nproc 2>/dev/null || echo 2)
start=$SECONDS
cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake \
  -DPROXBASE_WERROR=$werror ${PROXBASE_CMAKE_ARGS:-} >/dev/null
targets=$(cat build-arm64/qemu_test_targets.txt)
[[ -n $targets ]] || { echo "test_arm64: no build-arm64/qemu_test_targets.txt" >&2; exit 1; }
# shellcheck disable=SC2086 # a list of target names
cmake --build build-arm64 -j "$jobs" --target $targets
built=$SECONDS
status=0
ctest --test-dir build-arm64 -L unit --output-on-failure -j "$jobs" "$@" || status=$?
echo "test_arm64: cross build $((built - start)) s, qemu tests and package $((SECONDS - built)) s"
exit $status
